"""flatservo_common: what vision, control and sim share (see the package description)."""
