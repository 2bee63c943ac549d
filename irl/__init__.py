"""emirl's tabular core (being written): see issue 2 for the API."""
