"""Entry point of the frozen application: no arguments opens the GUI on the last rig (the
macro twin the first time); any arguments run the ``slgui`` command line."""
import multiprocessing
import os
import sys


def main() -> int:
    multiprocessing.freeze_support()
    # numba caches compiled kernels next to their source, which a bundle does not have:
    # keep them in the user's cache folder so only the first run pays the compile time
    from platformdirs import user_cache_dir

    os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(user_cache_dir("slgui"), "numba"))
    if len(sys.argv) > 1:
        from slgui.cli.main import main as cli_main

        return cli_main(sys.argv[1:])
    from slgui_app.main import main as gui_main

    return gui_main() or 0


if __name__ == "__main__":
    sys.exit(main())
