"""Domain MDPs: UAV reconnaissance grid and ball sorting (no MuJoCo here)."""
