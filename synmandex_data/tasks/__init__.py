"""Generator side of the task suite: scripted transitions of the Handover / PickPlace / InGrasp
protocols, two-hand keyframe pairing, trial execution and the ``task-eval`` command (Tables 6-7)."""
