"""Pictures for people: from states and label images to RGB arrays.

The same drawings serve ``snapshot``, the live viewer, videos and the report's layout
figures: ``world`` (the table from above), ``camera`` (a robot's view with its zones and
blobs), ``frame`` (the viewer's and the recordings' whole picture of a running
simulation), ``palette`` (the colours). They use PIL only; nothing here is imported by
the simulation core.
"""
