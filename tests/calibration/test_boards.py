"""Board specs: parsing, object-point conventions, and detection of each target type."""
import cv2
import numpy as np
import pytest

from slgui.core.calibration.boards import BoardSpec, aruco_dictionary
from slgui.core.calibration.detect import BoardNotFoundError, detect_board, to_gray8


def test_parse_all_kinds_round_trip():
    for text in ("checker:9x6:25", "circles:4x11:20", "dots:7x5:0.125",
                 "charuco:5x7:40:20:DICT_6X6_250"):
        b = BoardSpec.parse(text)
        assert BoardSpec.parse(str(b)) == b
        assert BoardSpec.from_dict(b.to_dict()) == b
    b = BoardSpec.parse("charuco:5x7:40:20:10")           # dictionary by number
    assert b.n_points == 24 and b.pattern_size == (4, 6)


@pytest.mark.parametrize("text, words", [
    ("checker:9x6", "board spec must be"),
    ("checker:9by6:25", "COLSxROWS"),
    ("checker:9x6:abc", "numbers"),
    ("checker:9x6:-2", "> 0"),
    ("checker:7x7:10", "square board"),
    ("checker:1x6:10", "at least"),
    ("hexagons:9x6:10", "board spec must be"),
    ("charuco:5x7:40:50:DICT_6X6_250", "marker size"),
    ("charuco:5x7:40:20:DICT_NOPE", "unknown ArUco dictionary"),
])
def test_bad_specs_name_the_problem(text, words):
    with pytest.raises(ValueError, match=words):
        BoardSpec.parse(text)


def test_object_points_follow_opencv_layouts():
    ch = BoardSpec.parse("checker:9x6:25").object_points()
    assert ch.shape == (54, 3) and np.allclose(ch[1], [25, 0, 0]) and np.allclose(ch[9], [0, 25, 0])
    ci = BoardSpec.parse("circles:4x11:20").object_points()
    # OpenCV calibration sample: ((2j + i % 2) s, i s)
    assert np.allclose(ci[0], [0, 0, 0]) and np.allclose(ci[1], [40, 0, 0])
    assert np.allclose(ci[4], [20, 20, 0])
    cb = BoardSpec.parse("charuco:5x7:40:20:DICT_6X6_250")
    ref = cb.charuco_board().getChessboardCorners()
    assert np.allclose(cb.object_points(), ref)
    assert aruco_dictionary("6X6_250").bytesList.shape == aruco_dictionary(10).bytesList.shape


def _board_image(board, px_per_mm=4.0, border=40):
    """A fronto-parallel rendering of ``board`` (OpenCV's own board drawers / a drawn grid)."""
    if board.kind == "charuco":
        size = (int(board.cols * board.pitch * px_per_mm), int(board.rows * board.pitch * px_per_mm))
        img = board.charuco_board().generateImage(size, marginSize=0)
        return cv2.copyMakeBorder(img, border, border, border, border, cv2.BORDER_CONSTANT, value=255)
    obj = board.object_points()[:, :2] * px_per_mm
    w = int(obj[:, 0].max() + 2 * border + 2 * board.pitch * px_per_mm)
    h = int(obj[:, 1].max() + 2 * border + 2 * board.pitch * px_per_mm)
    img = np.full((h, w), 255, np.uint8)
    off = border + board.pitch * px_per_mm
    if board.kind == "checker":
        s = board.pitch * px_per_mm
        for i in range(-1, board.rows):
            for j in range(-1, board.cols):
                if (i + j) % 2 == 0:
                    x0, y0 = off + j * s, off + i * s
                    cv2.rectangle(img, (int(round(x0)), int(round(y0))),
                                  (int(round(x0 + s)) - 1, int(round(y0 + s)) - 1), 0, -1)
    else:
        r = board.pitch * px_per_mm * (0.35 if board.kind == "dots" else 0.6)
        for x, y in obj:
            cv2.circle(img, (int(round(x + off)), int(round(y + off))), int(round(r)), 0, -1,
                       lineType=cv2.LINE_AA)
    return img


@pytest.mark.parametrize("text", ["checker:9x6:10", "circles:4x11:8", "dots:7x5:10",
                                  "charuco:5x7:12:7:DICT_6X6_250"])
def test_each_board_kind_is_detected_with_its_grid(text):
    board = BoardSpec.parse(text)
    img = cv2.GaussianBlur(_board_image(board), (0, 0), 0.8)
    det = detect_board(img, board)
    assert det.n == board.n_points and det.complete
    # the detected points are a homography image of the board points (right order)
    H, _ = cv2.findHomography(det.object_points[:, :2], det.points, 0)
    q = cv2.perspectiveTransform(det.object_points[None, :, :2], H)[0]
    assert np.sqrt(np.mean(np.sum((q - det.points) ** 2, axis=1))) < 0.5


def test_board_not_found_is_a_value_error_naming_the_image():
    board = BoardSpec.parse("checker:9x6:10")
    with pytest.raises(BoardNotFoundError, match="pose 7.*board not found"):
        detect_board(np.full((240, 320), 128, np.uint8), board, what="pose 7")
    assert issubclass(BoardNotFoundError, ValueError)


def test_to_gray8_accepts_colour_16bit_and_float():
    rng = np.random.default_rng(0)
    g = rng.integers(0, 255, (20, 30)).astype(np.uint8)
    assert to_gray8(g) is not None and to_gray8(g).dtype == np.uint8
    assert to_gray8(np.dstack([g, g, g])).shape == (20, 30)
    assert to_gray8(g.astype(np.uint16) * 256).dtype == np.uint8
    assert to_gray8(g.astype(np.float32) / 255).max() == 255
    with pytest.raises(ValueError, match="2D"):
        to_gray8(np.zeros(5))


def test_dot_grid_uses_the_micro_dot_detector():
    from slgui.core.calibration.dotgrid import find_dot_grid

    board = BoardSpec.parse("dots:7x5:10")
    img = cv2.GaussianBlur(_board_image(board), (0, 0), 0.8)
    det = detect_board(img, board)
    ref = find_dot_grid(img, board.pattern_size, board.pitch)
    assert ref is not None and np.array_equal(det.points, np.asarray(ref, float))
    assert np.abs(det.points - (board.object_points()[:, :2] * 4.0 + 80)).max() < 0.01
