"""MJCF models, installed as the data package ``vif_mujoco.models`` (see pyproject.toml)."""
