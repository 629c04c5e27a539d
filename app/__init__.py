"""ExoCrutch service: REST API, page, viser scene, CLI (imports the engine, never the reverse)."""
