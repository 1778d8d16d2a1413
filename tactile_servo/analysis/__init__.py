"""A run read back: its series from a bag (or from the in-process driver), its metrics, figures
and report, and the data it made (a DDMPC dataset, a demonstration).

Each paper has its analysis: :mod:`~tactile_servo.analysis.bottle` (paper 000, with
:mod:`~tactile_servo.analysis.bottle_plots` and :mod:`~tactile_servo.analysis.velocity_noise`)
and :mod:`~tactile_servo.analysis.pad` (paper 001, with :mod:`~tactile_servo.analysis.pad_plots`
and :mod:`~tactile_servo.analysis.demonstration`); an experiment names its own
(``experiment.analysis.module``), :mod:`~tactile_servo.analysis.scoring` picks it. Reading bags:
:mod:`~tactile_servo.analysis.recording`; ``tactile-servo analyze``:
:mod:`~tactile_servo.analysis.report`.
"""
