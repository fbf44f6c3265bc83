"""``python -m slgui_app`` (or ``python -m app`` in a source checkout) starts the application."""
import sys

from .main import main

sys.exit(main())
