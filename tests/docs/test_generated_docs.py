"""The generated pages in resources/docs match the code, and the methods page covers the
thesis' equations."""
from slgui.docs.build import main as build_main
from slgui.docs.cli_reference import cli_reference
from slgui.docs.methods import EQUATIONS, _numbers, equation_index


def test_equation_reference_parser():
    assert _numbers("implements eq. 7 and eqs 20-22; see eqs. (41)-(44)") == {7, 20, 21, 22, 41}
    assert _numbers("eqs 3-5") == {3, 4, 5} and _numbers("equation") == set()


def test_cli_reference_lists_every_command():
    text = cli_reference()
    for cmd in ("patterns", "decode", "scan", "simulate"):
        assert f"## `slgui {cmd}`" in text
    assert "--preset" in text and "**required**" in text


def test_most_thesis_equations_are_implemented():
    idx = equation_index()
    for n in (6, 7, 19, 22, 26, 35, 37, 49):
        assert idx.get(n), f"eq. {n} has no implementation"
    assert len(idx) >= 0.9 * len(EQUATIONS)


def test_committed_pages_are_up_to_date():
    assert build_main(["--check"]) == 0, "run: python -m slgui.docs.build"
