"""ExoCrutch service: REST API, browser page, viser scene, CLI (imports the engine, never the reverse)."""
