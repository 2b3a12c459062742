from hypothesis import HealthCheck, settings

# Random grasps are a few dozen numbers each; CI machines are shared and slow.
settings.register_profile(
    "graspopt",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large],
    derandomize=False,
)
settings.load_profile("graspopt")
