"""The local web page: the robot drawn from its joint angles, the conversation and each turn's timing."""
