"""Command-line flags that make headless Chromium render ``replay.html`` with no display.

Software WebGL (SwiftShader) and no network or first-run chatter; ``--use-gl=swiftshader``
gives a blank page with Debian's Chromium, so it is not among them. Used by the README
figure script and the browser tests.
"""

HEADLESS_CHROMIUM_FLAGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
