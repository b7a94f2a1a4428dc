"""Comparisons with the paper (Tan et al., MMT 186 (2023) 105348), one module per family.

``rows`` defines a comparison row and the verdicts; ``geometry`` (Table 2), ``stiffness``
(Figs. 13/14 against the ISO 6336-1 band), ``fe`` (Tables 4, 5 and Fig. 18), ``variants``
(Fig. 28 like for like), ``ringshape`` (Figs. 17 and 24: ring shape and ring-tooth response
by order), ``toothloads`` (Figs. 19/27: tooth-load shape, the stiffness decomposition),
``torque`` (Figs. 29-35: torque dip and drop, RFCDM against RM), ``table6`` (Table 6 trends
and the study report); ``registry`` runs
them and ``report`` writes report.md and the JSON. Layer: after results/runs, beside
rating/plots/studies (docs/ARCHITECTURE.md); the Table 6 case configurations come from the
caller (the command line builds them with ``planetflex.studies.cases``).
"""
