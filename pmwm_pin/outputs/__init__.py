"""What pmwm writes for people and other tools: figures, meshcat scenes, reports, bundles, MJCF."""
