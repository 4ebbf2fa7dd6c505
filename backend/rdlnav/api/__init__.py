"""The web API: FastAPI app, lifespan, routes and websockets."""

from rdlnav.api.app import AppCfg, create_app

__all__ = ["AppCfg", "create_app"]
