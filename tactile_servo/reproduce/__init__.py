"""``tactile-servo reproduce``: every claim of both papers run, scored and reported in one
command (:mod:`.command`): what runs (:mod:`.plan`), the verdicts (:mod:`.claims`), the figures
(:mod:`.figures`), the report and the README's table (:mod:`.documents`)."""
