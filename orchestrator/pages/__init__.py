"""index.html of a run, reproduce or sweep folder: one self-contained page (Jinja2 templates shipped
with the package, every figure inline as a data: URI, interactive figures with their JavaScript
inline), so that it opens offline from anywhere, e-mailed or copied (docs/usage.md)."""
