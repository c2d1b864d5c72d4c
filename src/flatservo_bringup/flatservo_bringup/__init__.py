"""flatservo_bringup: see the package description (package.xml)."""
