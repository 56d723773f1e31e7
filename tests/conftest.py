"""pytest setup shared by the test files."""

from assets import ASSETS


def pytest_report_header(config):
    return f"photometria test assets: {ASSETS}" + ("" if ASSETS.is_dir() else " (missing: asset tests will fail)")
