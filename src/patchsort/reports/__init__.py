"""Reports of store folders: tables, figures and ``report.md``, from stored trials alone.

``build.build_report(folder)`` reads a store and writes the report its manifest asks for:
``paper`` (the reproduction's figures 5-7 and claims), ``compare`` (the controller
comparison), ``stability`` (the stability benchmark's tables). ``common`` holds what they
share: writing a figure, the setup lines, number formatting. Nothing here runs a trial;
nothing in ``experiments`` imports this package.
"""
