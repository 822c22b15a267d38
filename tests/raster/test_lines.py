"""Pixel-exact checks of the line rule stated at the top of raster/lines.py.

Every expected mask below was worked out by hand from that rule: columns
(rows, for y-major) whose centers lie in [min, max) of the major axis, and
in each one the floor of the exact minor coordinate at that center. The
working is in the comments so that a failure can be checked on paper.

Masks are printed the way one looks at a picture: the first line is the
TOP row (highest y). Buffers store row 0 at the bottom, so every literal
mask is flipped with [::-1] before comparing.
"""

import math

import numpy as np
import pytest

from scanshade.raster.lines import draw_lines, triangle_edges

INK = (1.0, 0.5, 0.25)


def blank(width, height):
    return np.zeros((height, width, 3), dtype=np.float32)


def lit(color_buf):
    """0/1 mask of the pixels that were written, indexed [y, x] like the buffer."""
    return color_buf.any(axis=2).astype(np.uint8)


def picture(rows_top_first):
    """A mask written top row first, turned into buffer order (row 0 at the bottom)."""
    return np.array(rows_top_first, dtype=np.uint8)[::-1]


def draw(segments, width, height, depth_buf=None, depth_test=False, color=INK, color_buf=None):
    """Draw [(x0, y0, z0, x1, y1, z1), ...]; return (color_buf, fragments written)."""
    if color_buf is None:
        color_buf = blank(width, height)
    ends = np.array(segments, dtype=np.float64).reshape(-1, 6).T
    written = draw_lines(*ends, color_buf, depth_buf, color, depth_test)
    return color_buf, written


def flat(x0, y0, x1, y1, z=0.5):
    """A segment at constant depth."""
    return (x0, y0, z, x1, y1, z)


# --- which pixels ---------------------------------------------------------


def test_horizontal_segment_lights_columns_whose_centers_are_in_half_open_span():
    # Centers 1.5 .. 5.5 lie in [1.0, 6.0); 6.5 does not. Row floor(2.5) = 2.
    buf, written = draw([flat(1.0, 2.5, 6.0, 2.5)], width=8, height=5)
    expected = picture([
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 1, 1, 1, 1, 1, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 5
    np.testing.assert_array_equal(buf[2, 1], np.float32(INK))


def test_direction_does_not_matter():
    forward, _ = draw([flat(1.0, 2.5, 6.0, 2.5), flat(0.3, 0.2, 7.7, 4.6)], width=8, height=5)
    backward, _ = draw([flat(6.0, 2.5, 1.0, 2.5), flat(7.7, 4.6, 0.3, 0.2)], width=8, height=5)
    np.testing.assert_array_equal(forward, backward)


def test_segment_on_a_row_boundary_lights_the_row_above():
    # y = 2.0 exactly: floor(2.0) = 2. Centers 0.5 .. 3.5 lie in [0, 4).
    buf, written = draw([flat(0.0, 2.0, 4.0, 2.0)], width=4, height=4)
    expected = picture([
        [0, 0, 0, 0],
        [1, 1, 1, 1],
        [0, 0, 0, 0],
        [0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 4


def test_45_degree_diagonals_step_by_columns():
    # |dx| == |dy| counts as x-major. Centers 1.5 .. 4.5 lie in [1, 5).
    # Rising (1,1)-(5,5): y = x, rows floor(1.5 .. 4.5) = 1 .. 4.
    # Falling (1,5)-(5,1): y = 6 - x, rows floor(4.5 .. 1.5) = 4 .. 1.
    rising, n_rising = draw([flat(1.0, 1.0, 5.0, 5.0)], width=6, height=6)
    falling, n_falling = draw([flat(1.0, 5.0, 5.0, 1.0)], width=6, height=6)
    np.testing.assert_array_equal(lit(rising), picture([
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, 0],
        [0, 0, 0, 1, 0, 0],
        [0, 0, 1, 0, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
    ]))
    np.testing.assert_array_equal(lit(falling), picture([
        [0, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [0, 0, 1, 0, 0, 0],
        [0, 0, 0, 1, 0, 0],
        [0, 0, 0, 0, 1, 0],
        [0, 0, 0, 0, 0, 0],
    ]))
    assert n_rising == n_falling == 4


def test_45_degree_tie_goes_to_x_major():
    # (1.375, 1.625)-(5.375, 5.625), y = x + 0.25. Stepped by columns:
    # centers 1.5 .. 4.5 lie in [1.375, 5.375), rows floor(1.75 .. 4.75),
    # so (1, 1) .. (4, 4). Stepped by rows it would have been (2, 2) .. (5, 5).
    buf, written = draw([flat(1.375, 1.625, 5.375, 5.625)], width=7, height=7)
    np.testing.assert_array_equal(lit(buf), picture([
        [0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, 0, 0],
        [0, 0, 0, 1, 0, 0, 0],
        [0, 0, 1, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
    ]))
    assert written == 4


def test_shallow_segment_rounds_rows_down():
    # (0.5, 0.75)-(7.5, 3.25): x-major, slope 2.5/7 = 5/14. Centers 0.5 .. 6.5
    # lie in [0.5, 7.5); 7.5 does not. y(c) = 0.75 + (c - 0.5) * 5/14:
    #   c=0.5: 0.750  c=1.5: 1.107  c=2.5: 1.464  c=3.5: 1.821
    #   c=4.5: 2.179  c=5.5: 2.536  c=6.5: 2.893
    buf, written = draw([flat(0.5, 0.75, 7.5, 3.25)], width=8, height=4)
    expected = picture([
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, 1, 1, 0],
        [0, 1, 1, 1, 0, 0, 0, 0],
        [1, 0, 0, 0, 0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 7


def test_steep_segment_is_y_major():
    # (1.25, 0)-(3.25, 7): |dy| > |dx|, so one fragment per row. Centers
    # 0.5 .. 6.5 lie in [0, 7); 7.5 does not. x(r) = 1.25 + r * 2/7:
    #   r=0.5: 1.393  r=1.5: 1.679  r=2.5: 1.964  r=3.5: 2.250
    #   r=4.5: 2.536  r=5.5: 2.821  r=6.5: 3.107
    buf, written = draw([flat(1.25, 0.0, 3.25, 7.0)], width=5, height=8)
    expected = picture([
        [0, 0, 0, 0, 0],
        [0, 0, 0, 1, 0],
        [0, 0, 1, 0, 0],
        [0, 0, 1, 0, 0],
        [0, 0, 1, 0, 0],
        [0, 1, 0, 0, 0],
        [0, 1, 0, 0, 0],
        [0, 1, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 7


def test_segment_partly_outside_the_buffer_is_clipped():
    # (-2, -1.125)-(8, 3.875) in a 6 x 2 buffer; slope 1/2.
    # y(c) = -1.125 + (c + 2) / 2:
    #   c=-0.5: -0.375 (column -1: off the left, and below)
    #   c= 0.5:  0.125 -> row 0    c=1.5: 0.625 -> row 0
    #   c= 2.5:  1.125 -> row 1    c=3.5: 1.625 -> row 1
    #   c= 4.5:  2.125, c=5.5: 2.625 (off the top)
    #   c= 6.5, 7.5: off the right
    buf, written = draw([flat(-2.0, -1.125, 8.0, 3.875)], width=6, height=2)
    expected = picture([
        [0, 0, 1, 1, 0, 0],
        [1, 1, 0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 4


def test_steep_segment_partly_outside_the_buffer_is_clipped():
    # (2.5, -3)-(0.5, 5) in a 3 x 3 buffer: y-major, x(r) = 2.5 - (r + 3) / 4.
    #   r=0.5: 1.625 -> column 1   r=1.5: 1.375 -> 1   r=2.5: 1.125 -> 1
    #   rows -3 .. -1 are below the buffer, rows 3 and 4 above it.
    buf, written = draw([flat(2.5, -3.0, 0.5, 5.0)], width=3, height=3)
    expected = picture([
        [0, 1, 0],
        [0, 1, 0],
        [0, 1, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 3


def test_far_endpoints_are_clipped_by_range():
    # Endpoints a million pixels away on both sides: every column, row 1.
    buf, written = draw([flat(-1.0e6, 1.5, 1.0e6, 1.5)], width=4, height=3)
    expected = picture([
        [0, 0, 0, 0],
        [1, 1, 1, 1],
        [0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 4


def test_segments_entirely_outside_draw_nothing():
    segments = [
        flat(-5.0, 1.5, -0.5, 1.5),   # left: last center -0.5 is not in [-5, -0.5)
        flat(4.0, 0.5, 9.0, 2.5),     # right: first center 4.5 is past the width 4
        flat(0.5, 3.0, 3.5, 7.0),     # above
        flat(0.0, -2.0, 3.0, -0.1),   # below: y(c) < 0 all along
    ]
    buf, written = draw(segments, width=4, height=3)
    assert written == 0
    assert not buf.any()


# --- outlines ---------------------------------------------------------------


def test_consecutive_segments_share_no_fragment_and_leave_no_gap():
    # (0.5, 0.5) -> (3.5, 1.5) -> (6.5, 0.5): the shared end (3.5, 1.5) is a
    # pixel center. [0.5, 3.5) holds centers 0.5 .. 2.5; [3.5, 6.5) holds
    # 3.5 .. 5.5, so column 3 belongs to the second segment only.
    #   first:  y(c) = 0.5 + (c - 0.5) / 3: 0.5, 0.833, 1.167 -> rows 0, 0, 1
    #   second: y(c) = 1.5 - (c - 3.5) / 3: 1.5, 1.167, 0.833 -> rows 1, 1, 0
    buf, written = draw([flat(0.5, 0.5, 3.5, 1.5), flat(3.5, 1.5, 6.5, 0.5)], width=7, height=2)
    expected = picture([
        [0, 0, 1, 1, 1, 0, 0],
        [1, 1, 0, 0, 0, 1, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 6


def test_triangle_outline_writes_every_pixel_once():
    # Triangle A(1, 1), B(6.5, 0.5), C(6.5, 6.5), edges AB, BC, CA.
    #   AB: x-major, centers 1.5 .. 5.5 in [1, 6.5); y = 1 - (x - 1) / 11
    #       runs from 0.955 down to 0.591: row 0, columns 1 .. 5.
    #   BC: vertical, y-major, centers 0.5 .. 5.5 in [0.5, 6.5): column 6,
    #       rows 0 .. 5.
    #   CA: |dx| == |dy|, x-major, centers 1.5 .. 5.5 in [1, 6.5); y = x:
    #       (1, 1), (2, 2), (3, 3), (4, 4), (5, 5).
    # At A both AB and CA claim column 1, but in rows 0 and 1; at B only BC
    # claims (6, 0). C, the center of pixel (6, 6), is the end of both BC and
    # CA along their major axes, so neither lights it: the tip loses a pixel.
    a, b = triangle_edges(np.array([[0, 1, 2]]))
    vertices = np.array([[1.0, 1.0, 0.5], [6.5, 0.5, 0.5], [6.5, 6.5, 0.5]])
    segments = np.hstack([vertices[a], vertices[b]])
    buf, written = draw(segments, width=8, height=8)
    expected = picture([
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 1, 1, 0],
        [0, 0, 0, 0, 1, 0, 1, 0],
        [0, 0, 0, 1, 0, 0, 1, 0],
        [0, 0, 1, 0, 0, 0, 1, 0],
        [0, 1, 0, 0, 0, 0, 1, 0],
        [0, 1, 1, 1, 1, 1, 1, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == expected.sum() == 16  # no pixel written twice


def test_vertex_where_both_edges_start_may_be_written_twice():
    # The known price of the rule: from (1.5, 2.25) both segments run right,
    # so both claim column 1, and both land in row 2 there.
    #   up:   y(c) = 2.25 + (c - 1.5) / 2: 2.25, 2.75, 3.25, 3.75 -> rows 2, 2, 3, 3
    #   down: y(c) = 2.25 - (c - 1.5) / 2: 2.25, 1.75, 1.25, 0.75 -> rows 2, 1, 1, 0
    buf, written = draw([flat(1.5, 2.25, 5.5, 4.25), flat(1.5, 2.25, 5.5, 0.25)], width=6, height=4)
    expected = picture([
        [0, 0, 0, 1, 1, 0],
        [0, 1, 1, 0, 0, 0],
        [0, 0, 1, 1, 0, 0],
        [0, 0, 0, 0, 1, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == expected.sum() + 1 == 8


# --- depth ------------------------------------------------------------------


def half_and_half(width, height, left, right):
    depth = np.full((height, width), right, dtype=np.float32)
    depth[:, : width // 2] = left
    return depth


def test_depth_test_hides_the_part_behind_nearer_faces():
    # Row 1, columns 0 .. 7 at z = 0.5; columns 0 .. 3 hold 0.3 (nearer).
    depth = half_and_half(8, 3, left=0.3, right=1.0)
    before = depth.copy()
    buf, written = draw([flat(0.0, 1.5, 8.0, 1.5, z=0.5)], 8, 3, depth, depth_test=True)
    expected = picture([
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, 1, 1, 1],
        [0, 0, 0, 0, 0, 0, 0, 0],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 4
    np.testing.assert_array_equal(depth, before)  # lines never write depth


def test_depth_equal_passes_after_rounding_to_float32():
    # float32(0.7) < 0.7, so only a comparison at the buffer's precision
    # lets an edge at exactly its face's depth through (LEQUAL).
    depth = np.full((2, 4), 0.7, dtype=np.float32)
    assert float(depth[0, 0]) < 0.7
    buf, written = draw([flat(0.0, 0.5, 4.0, 0.5, z=0.7)], 4, 2, depth, depth_test=True)
    assert written == 4
    np.testing.assert_array_equal(lit(buf)[0], [1, 1, 1, 1])


def test_depth_is_interpolated_along_the_major_axis():
    # z from 0 at x = 0 to 1 at x = 8: z(c) = c / 8 = 0.0625, 0.1875, 0.3125,
    # 0.4375 | 0.5625, ... so against 0.5 only columns 0 .. 3 pass.
    depth = np.full((1, 8), 0.5, dtype=np.float32)
    buf, written = draw([(0.0, 0.5, 0.0, 8.0, 0.5, 1.0)], 8, 1, depth, depth_test=True)
    np.testing.assert_array_equal(lit(buf), picture([[1, 1, 1, 1, 0, 0, 0, 0]]))
    assert written == 4


def test_depth_buffer_is_ignored_without_the_depth_test():
    depth = np.zeros((3, 8), dtype=np.float32)  # everything nearer than the line
    _, written = draw([flat(0.0, 1.5, 8.0, 1.5, z=0.5)], 8, 3, depth, depth_test=False)
    assert written == 8


# --- degenerate input -------------------------------------------------------


def test_zero_length_segment_draws_nothing():
    # Even at a pixel center, whose column would otherwise be claimed.
    buf, written = draw([flat(2.5, 1.5, 2.5, 1.5), flat(0.0, 0.0, 0.0, 0.0)], width=4, height=3)
    assert written == 0
    assert not buf.any()


@pytest.mark.parametrize("slot", range(6))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_segment_is_skipped_and_the_others_drawn(slot, bad):
    broken = [0.5, 1.5, 0.5, 3.5, 1.5, 0.5]
    broken[slot] = bad
    depth = np.ones((3, 4), dtype=np.float32)
    buf, written = draw([broken, flat(0.0, 0.5, 4.0, 0.5)], 4, 3, depth, depth_test=True)
    expected = picture([
        [0, 0, 0, 0],
        [0, 0, 0, 0],
        [1, 1, 1, 1],
    ])
    np.testing.assert_array_equal(lit(buf), expected)
    assert written == 4


def test_no_segments_draw_nothing():
    buf = blank(4, 3)
    empty = np.empty(0)
    assert draw_lines(empty, empty, empty, empty, empty, empty, buf, None, INK, False) == 0
    assert not buf.any()


def test_pixels_not_on_the_line_keep_their_color():
    background = np.float32([0.1, 0.2, 0.3])
    buf = np.broadcast_to(background, (3, 4, 3)).copy()
    draw([flat(0.0, 1.5, 4.0, 1.5)], 4, 3, color=(0.0, 0.0, 0.0), color_buf=buf)
    np.testing.assert_array_equal(buf[1], np.zeros((4, 3), dtype=np.float32))
    np.testing.assert_array_equal(buf[[0, 2]], np.broadcast_to(background, (2, 4, 3)))


# --- argument checks --------------------------------------------------------


def test_depth_test_without_a_depth_buffer_is_refused():
    with pytest.raises(ValueError, match="depth"):
        draw([flat(0.0, 0.5, 4.0, 0.5)], 4, 1, None, depth_test=True)


def test_color_buffer_must_be_float32():
    segment = np.array([[0.0], [0.5], [0.5], [4.0], [0.5], [0.5]])
    with pytest.raises(TypeError, match="float32"):
        draw_lines(*segment, np.zeros((1, 4, 3)), None, INK, False)


def test_endpoint_arrays_must_have_one_length():
    buf = blank(4, 1)
    with pytest.raises(ValueError, match="same length"):
        draw_lines([0.0], [0.5], [0.5], [4.0, 1.0], [0.5], [0.5], buf, None, INK, False)


# --- triangle_edges -----------------------------------------------------------


def test_triangle_edges_lists_three_edges_per_triangle_in_order():
    a, b = triangle_edges(np.array([[0, 1, 2], [2, 1, 3]]))
    np.testing.assert_array_equal(a, [0, 1, 2, 2, 1, 3])
    np.testing.assert_array_equal(b, [1, 2, 0, 1, 3, 2])
    assert a.dtype == b.dtype == np.int64


def test_triangle_edges_of_no_triangles_is_empty():
    a, b = triangle_edges(np.empty((0, 3), dtype=np.int64))
    assert a.shape == b.shape == (0,)


def test_triangle_edges_refuses_other_shapes():
    with pytest.raises(ValueError, match=r"\(T, 3\)"):
        triangle_edges(np.array([0, 1, 2]))
