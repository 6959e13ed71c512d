"""Pictures for people: pure functions from states and label images to RGB arrays.

The same drawings serve ``snapshot``, the live viewer, videos and the report's layout
figures. They use PIL only; nothing here is imported by the simulation core.
"""
