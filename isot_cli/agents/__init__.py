"""The actors of a trial: the leader's script (``leader``), the follower protocol and the grasp logic both followers
share (``follower``), the robot follower (``robot``), the human follower (``human_follower``) and its arm
(``human_arm``)."""
