"""Mission lifecycle services: the pipeline end to end, scenario loading, execution supervision."""
