"""What the scenarios share: running a plan to a verdict (``run``), turning camera detections
into a track (``perception``) and a one-shot start event (``trigger``)."""
