"""HTTP routes: map → call → map. Each module holds one resource's router."""
