"""The browser studio (all viser code): the panel, the 3-D scene, the document and its data
directory, and one controller part per thing the user does (:mod:`app.studio.actions`)."""
