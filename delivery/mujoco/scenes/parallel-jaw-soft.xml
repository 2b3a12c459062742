<!-- graspopt's parallel-jaw gripper with soft-finger pads (graspopt.mujoco; docs/mujoco.md).
     Two jaws on slide joints along x, each on a position servo, press spherical pads (condim 4:
     a soft finger, with torsional friction) on the x faces of a 0.1 kg box. Primitives only.
     Keyframe "grasp": the servos' set-points squeeze the box; settle from it before reading. -->
<mujoco model="parallel-jaw-soft">
  <option timestep="0.001" cone="elliptic" noslip_iterations="100" noslip_tolerance="1e-10" integrator="implicitfast"/>
  <default>
    <joint type="slide" damping="2" armature="0.01"/>
    <geom contype="0" conaffinity="0" rgba="0.55 0.6 0.7 1"/>
    <position kp="400" kv="4" forcerange="-6 6" forcelimited="true"/>
    <default class="pad">
      <geom type="sphere" size="0.01" mass="0.01" contype="1" conaffinity="1" condim="4"
            friction="0.8 0.004 0.0001" solref="0.005 1" solimp="0.95 0.95 0.001" rgba="0.2 0.5 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1"/>
    <body name="palm" pos="0 0 0.16">
      <geom type="box" size="0.07 0.015 0.01" rgba="0.3 0.3 0.35 1"/>
      <body name="left_jaw" pos="-0.06 0 0" gravcomp="1">
        <joint name="left" axis="1 0 0"/>
        <geom type="box" pos="0 0 -0.03" size="0.005 0.01 0.03" mass="0.05"/>
        <geom name="left_pad" class="pad" pos="0.02 0 -0.06"/>
        <geom type="capsule" fromto="0 0 -0.06 0.012 0 -0.06" size="0.004"/>
      </body>
      <body name="right_jaw" pos="0.06 0 0" gravcomp="1">
        <joint name="right" axis="-1 0 0"/>
        <geom type="box" pos="0 0 -0.03" size="0.005 0.01 0.03" mass="0.05"/>
        <geom name="right_pad" class="pad" pos="-0.02 0 -0.06"/>
        <geom type="capsule" fromto="0 0 -0.06 -0.012 0 -0.06" size="0.004"/>
      </body>
    </body>
    <body name="box" pos="0 0 0.1">
      <freejoint name="box"/>
      <geom name="box" type="box" size="0.03 0.03 0.03" mass="0.1" contype="1" conaffinity="1"
            condim="4" friction="0.8 0.004 0.0001" rgba="0.85 0.55 0.25 1"/>
    </body>
  </worldbody>
  <actuator>
    <position name="left" joint="left"/>
    <position name="right" joint="right"/>
  </actuator>
  <keyframe>
    <key name="grasp" qpos="0 0  0 0 0.1 1 0 0 0" ctrl="0.004 0.004"/>
  </keyframe>
</mujoco>
