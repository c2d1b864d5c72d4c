"""flatservo_experiments: see the package description (package.xml)."""
