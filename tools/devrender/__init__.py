"""devrender: a third, independent renderer of aerial scenes for DEVELOPMENT data (issue 13).

Perception may train and tune on what it draws. It was written without reading the project's own scene
renderer, the evaluation renderer (tools/altrender) or perception, from DESIGN.md's scenario format and the
ontology alone; see README.md.
"""
