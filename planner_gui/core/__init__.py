"""Pure numpy planning core: geometry, elevation error, redundancy, cost, standards.

Nothing in this package imports Qt.
"""
