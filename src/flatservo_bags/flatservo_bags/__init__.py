"""flatservo_bags: see the package description (package.xml)."""
