"""Import the package before pytest collects its modules as doctests.

With ``--import-mode=importlib`` pytest loads a collected module itself unless it is
already imported; collecting ``src/rpfc/errors.py`` first imports its parent package,
which imports ``rpfc.errors``, and pytest's own copy would then replace it, leaving two
``ScenarioError`` classes. Importing ``rpfc`` here (cheap: its names are imported on
first use) makes pytest find the package's own modules.
"""

import rpfc  # noqa: F401
