"""rclpy scripts for t2grid (plot_bag, drive, live_plot). They run as `ros2 run t2grid_py NAME`
after `colcon build` in ros_ws, or from a plain venv as `python -m t2grid_py.NAME`."""
