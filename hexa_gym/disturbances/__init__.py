"""Each disturbance written once, engine-free: turbulence spectra, sensing models, wind and payload schedules."""
