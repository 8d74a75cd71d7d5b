"""Live views of the selected scenario and the cost–accuracy chart (pyqtgraph)."""
