"""Scenarios, projects and the project file (no Qt)."""
