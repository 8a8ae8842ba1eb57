"""Line studies: a chainage range of a line, run by several trains, split into windows that
run as ordinary jobs on the queue (embedded or Celery), then stitched into one result per
line section.

- :mod:`.schemas`: the request and response models;
- :mod:`.inputs`: the line version and recording a study reads;
- :mod:`.create`: plan the windows, check each window's scenario, store the study and its
  window jobs, hand them to the queue;
- :mod:`.settle`: the one owner of a study's status: derived from its window jobs while they
  run, and once all have finished, the stitched sections, envelopes, checks and alerts;
- :mod:`.views`: sections, envelopes and a section's history across studies;
- :mod:`.report`: the printable HTML report.
"""
