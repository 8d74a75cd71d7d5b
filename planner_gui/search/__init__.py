"""Searching the plans (Qt-free): the cheapest plan that meets the client's accuracy (SPEC §13)."""
