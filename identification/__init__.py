"""Dynamic parameter identification of the T3KR."""
