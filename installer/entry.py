"""Entry point of the frozen application: no arguments opens the GUI on the last rig (the
macro twin the first time); any arguments run the ``slgui`` command line."""
import multiprocessing
import sys


def main() -> int:
    multiprocessing.freeze_support()
    if len(sys.argv) > 1:
        from slgui.cli.main import main as cli_main

        return cli_main(sys.argv[1:])
    from slgui_app.main import main as gui_main

    return gui_main() or 0


if __name__ == "__main__":
    sys.exit(main())
