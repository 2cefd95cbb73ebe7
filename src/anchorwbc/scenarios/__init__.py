"""Named scenarios: a world, a reference and a controller, run and summarised."""
