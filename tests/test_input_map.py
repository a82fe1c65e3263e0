"""The key table and the movement it implies, without a window."""

from raytracer.app.input_map import BINDINGS, action_for_key, help_text, movement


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


def test_keys_beyond_the_paper():
    from raytracer.core.rules import VIEWS

    assert action_for_key("F12") == "screenshot" and action_for_key("P") == "pause"
    assert action_for_key("R") == "reset" and action_for_key("F") == "fullscreen" and action_for_key("H") == "help"
    assert action_for_key("EQUAL") == action_for_key("KP_ADD") == "faster"
    assert action_for_key("MINUS") == action_for_key("KP_SUBTRACT") == "slower"
    assert [action_for_key(str(i)) for i in range(1, len(VIEWS) + 1)] == [f"view:{v}" for v in VIEWS]  # 1-7
    assert movement({"screenshot", "view:normals", "forward"}) == (1, 0, 0)


def test_every_key_is_bound_once_and_is_a_glfw_key():
    import glfw

    keys = [k for b in BINDINGS for k in b.keys]
    assert len(keys) == len(set(keys))
    assert all(hasattr(glfw, f"KEY_{k}") for k in keys)


def test_the_controls_page_shows_the_same_key_table():
    from pathlib import Path

    from raytracer.app.input_map import markdown_table

    page = (Path(__file__).resolve().parent.parent / "docs" / "controls.md").read_text()
    assert markdown_table() in page, "docs/controls.md's key table differs from raytracer/app/input_map.py"
