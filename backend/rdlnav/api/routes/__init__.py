"""The HTTP routers, one per resource; `rdlnav.api.app` includes them."""
