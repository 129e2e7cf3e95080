"""Monte Carlo sweeps and gain tuning: many headless flights on a process pool or a Ray cluster."""
