"""The face organ: eyes and a mouth that show the sentiment, blink, and move the mouth while the robot speaks."""
