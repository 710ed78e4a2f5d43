"""File formats: motions (our JSON, Webots .motion, CSV, MuJoCo keyframes, ROS 2 trajectories),
CPG motions (.cpg.json), the servo mapping written into robot.toml, the field checks they share,
and atomic writes.  Every bad field is an error naming the file and the field."""
