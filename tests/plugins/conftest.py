"""Put examples/plugins on sys.path, as a user would with PYTHONPATH, so that ``adrc_control`` imports.

The project runs pytest with ``--import-mode=importlib``, which does not add test folders
(nor examples/) to sys.path.
"""

import sys
from pathlib import Path

PLUGINS = Path(__file__).resolve().parents[2] / "examples" / "plugins"
if str(PLUGINS) not in sys.path:
    sys.path.insert(0, str(PLUGINS))
