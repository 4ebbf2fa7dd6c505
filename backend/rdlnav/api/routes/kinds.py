"""Controller kinds: the table the training page builds its choices from (loads no torch)."""

from __future__ import annotations

from fastapi import APIRouter

from rdlnav.api.schemas import KindPublic
from rdlnav.learning.kinds import KINDS

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.get("/kinds")
def kinds() -> list[KindPublic]:
    """Every controller kind, in the order of the kinds table, with its label and help line."""
    return [KindPublic(kind=k, label=s.label, help=s.help, paper=s.paper) for k, s in KINDS.items()]
