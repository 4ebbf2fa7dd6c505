"""Commands to the live session from HTTP routes: enqueue, await the reply, map refusals."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import HTTPException

from rdlnav.data import StorageError
from rdlnav.live import LiveSession, SessionError
from rdlnav.live import commands as cmd
from rdlnav.world import WorldFileError

__all__ = ["run_command"]


async def run_command(live: LiveSession, command: cmd.Command, timeout: float = 60.0) -> Any:
    """Enqueue a command and await its result; refusals become HTTP errors (409 a refusal by
    the session, 507 a write storage refused, 400 a bad world file, 504 no answer in time)."""
    live.submit(command)
    try:
        return await asyncio.wait_for(asyncio.wrap_future(command.reply), timeout)
    except SessionError as e:
        raise HTTPException(409, str(e)) from None
    except StorageError as e:
        raise HTTPException(507, str(e)) from None
    except WorldFileError as e:
        raise HTTPException(400, str(e)) from None
    except TimeoutError:
        raise HTTPException(504, "the simulation did not answer in time") from None
