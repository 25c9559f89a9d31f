"""The actors of a trial: the leader's script, the robot follower, the human follower."""
