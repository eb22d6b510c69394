"""The importer matrix tests (a package, so that this directory's conftest.py is imported as
``importers.conftest`` and does not shadow ``tests/python/conftest.py``, which other tests
import as ``conftest``)."""
