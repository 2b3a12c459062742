<!-- graspopt's three-finger fingertip grasp of a box (graspopt.mujoco; docs/mujoco.md).
     Three fingers of three hinges each (swing about z, two pitches) on position servos hold a
     0.1 kg box by its two x faces: one finger on +x, two opposed on -x. Primitives only.
     Keyframe "grasp": the servos' set-points squeeze the box; settle from it before reading. -->
<mujoco model="three-finger-box">
  <option timestep="0.001" cone="elliptic" noslip_iterations="100" noslip_tolerance="1e-10" integrator="implicitfast"/>
  <default>
    <joint type="hinge" damping="0.02" armature="0.0005"/>
    <geom contype="0" conaffinity="0" rgba="0.55 0.6 0.7 1"/>
    <position kp="5" kv="0.05" forcerange="-0.3 0.3" forcelimited="true"/>
    <default class="tip">
      <geom type="sphere" size="0.01" mass="0.005" contype="1" conaffinity="1" condim="3"
            friction="0.8 0.005 0.0001" solref="0.005 1" solimp="0.95 0.95 0.001" rgba="0.2 0.5 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1"/>
    <body name="box" pos="0 0 0.1">
      <freejoint name="box"/>
      <geom name="box" type="box" size="0.03 0.03 0.03" mass="0.1" contype="1" conaffinity="1"
            condim="3" friction="0.8 0.005 0.0001" rgba="0.85 0.55 0.25 1"/>
    </body>
    <body name="f1_base" pos="0.12 0.0 0.16" euler="0 0 0" gravcomp="1">
      <geom type="cylinder" size="0.008 0.01" mass="0.02" rgba="0.3 0.3 0.35 1"/>
      <body name="f1_l0" gravcomp="1">
        <joint name="f1_swing" axis="0 0 1"/>
        <geom type="sphere" size="0.007" mass="0.01" rgba="0.3 0.3 0.35 1"/>
        <body name="f1_l1" gravcomp="1">
          <joint name="f1_pitch1" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 -0.04 0 -0.01" size="0.006" mass="0.02"/>
          <body name="f1_l2" pos="-0.04 0 -0.01" gravcomp="1">
            <joint name="f1_pitch2" axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 -0.032 0 -0.04" size="0.005" mass="0.01"/>
            <geom name="f1_tip" class="tip" pos="-0.04 0 -0.05"/>
          </body>
        </body>
      </body>
    </body>
    <body name="f2_base" pos="-0.12 0.015 0.16" euler="0 0 180" gravcomp="1">
      <geom type="cylinder" size="0.008 0.01" mass="0.02" rgba="0.3 0.3 0.35 1"/>
      <body name="f2_l0" gravcomp="1">
        <joint name="f2_swing" axis="0 0 1"/>
        <geom type="sphere" size="0.007" mass="0.01" rgba="0.3 0.3 0.35 1"/>
        <body name="f2_l1" gravcomp="1">
          <joint name="f2_pitch1" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 -0.04 0 -0.01" size="0.006" mass="0.02"/>
          <body name="f2_l2" pos="-0.04 0 -0.01" gravcomp="1">
            <joint name="f2_pitch2" axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 -0.032 0 -0.04" size="0.005" mass="0.01"/>
            <geom name="f2_tip" class="tip" pos="-0.04 0 -0.05"/>
          </body>
        </body>
      </body>
    </body>
    <body name="f3_base" pos="-0.12 -0.015 0.16" euler="0 0 180" gravcomp="1">
      <geom type="cylinder" size="0.008 0.01" mass="0.02" rgba="0.3 0.3 0.35 1"/>
      <body name="f3_l0" gravcomp="1">
        <joint name="f3_swing" axis="0 0 1"/>
        <geom type="sphere" size="0.007" mass="0.01" rgba="0.3 0.3 0.35 1"/>
        <body name="f3_l1" gravcomp="1">
          <joint name="f3_pitch1" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 -0.04 0 -0.01" size="0.006" mass="0.02"/>
          <body name="f3_l2" pos="-0.04 0 -0.01" gravcomp="1">
            <joint name="f3_pitch2" axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 -0.032 0 -0.04" size="0.005" mass="0.01"/>
            <geom name="f3_tip" class="tip" pos="-0.04 0 -0.05"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="f1_swing" joint="f1_swing"/>
    <position name="f1_pitch1" joint="f1_pitch1"/>
    <position name="f1_pitch2" joint="f1_pitch2"/>
    <position name="f2_swing" joint="f2_swing"/>
    <position name="f2_pitch1" joint="f2_pitch1"/>
    <position name="f2_pitch2" joint="f2_pitch2"/>
    <position name="f3_swing" joint="f3_swing"/>
    <position name="f3_pitch1" joint="f3_pitch1"/>
    <position name="f3_pitch2" joint="f3_pitch2"/>
  </actuator>
  <keyframe>
    <key name="grasp" qpos="0 0 0.1 1 0 0 0  0 0 0  0 0 0  0 0 0"
         ctrl="0 -0.08 0.16  0 -0.04 0.08  0 -0.04 0.08"/>
  </keyframe>
</mujoco>
