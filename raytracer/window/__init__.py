"""The window: GLFW (glfw_window), the ImGui panel over app/panel_model (panel), and the headless
stand-in a replay draws into (null)."""
