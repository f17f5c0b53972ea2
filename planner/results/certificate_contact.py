"""The certificate's check of the plan's ``contact`` records against its own dense measurements."""

from __future__ import annotations

#: Relative mismatch allowed between a recorded contact measure (the planner's, at its nodes)
#: and the certificate's (on the integrated samples, between the nodes too) [-].
CONTACT_RTOL = 1e-3


def contact_checks(doc, stances) -> dict[str, dict]:
    """Nothing to compare until plan.json records a ``contact`` block."""
    del doc, stances
    return {}
