"""Planning with learned guidance: :class:`~transpath.planning.planners.Planner` and
:func:`~transpath.planning.planners.plan` (:mod:`~transpath.planning.planners`), the pyramid
for maps larger than the network's input (:mod:`~transpath.planning.pyramid`) and the
safeguard that bounds a misled search (:mod:`~transpath.planning.safeguard`). The front door
(``from transpath import Planner, plan``) is the usual way in."""
