"""The key table and the movement it implies, without a window."""

from raytracer.input_map import BINDINGS, action_for_key, help_text, movement


def test_paper_controls():
    assert action_for_key("W") == "forward" and action_for_key("S") == "back"
    assert action_for_key("A") == "left" and action_for_key("D") == "right"
    assert action_for_key("SPACE") == "up"
    assert action_for_key("LEFT_SHIFT") == "down" == action_for_key("RIGHT_SHIFT")
    assert action_for_key("ESCAPE") == "escape"
    assert action_for_key("Q") is None


def test_movement_combines_and_cancels():
    assert movement({"forward"}) == (1, 0, 0)
    assert movement({"forward", "back"}) == (0, 0, 0)
    assert movement({"left", "up"}) == (0, -1, 1)
    assert movement({"down", "right", "escape"}) == (0, 1, -1)


def test_help_lists_every_binding():
    text = help_text()
    for b in BINDINGS:
        assert b.help in text
    assert "Shift" in text and "Space" in text and "mouse" in text
