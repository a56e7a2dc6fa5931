"""Directives of the site generated from the code (see dribble_docs)."""


def register(app):
    pass
