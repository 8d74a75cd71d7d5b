# PyInstaller spec of the offline field-office build (Electrum's layout): one Analysis, a windowed
# ``planner-gui`` and a console ``planner-gui-cli`` sharing one COLLECT folder, ``dist/planner-gui/``.
#
#     pyinstaller --noconfirm packaging/planner_gui.spec     (packaging/build.sh does this in a clean venv)
#
# Build it in a venv holding only the runtime dependencies (PySide6-Essentials, pyqtgraph, numpy, openpyxl,
# Pillow) and PyInstaller: PyInstaller aborts when several Qt bindings are installed, and whatever else the
# venv has could be pulled in. pyqtgraph, openpyxl, numpy and PySide6 use PyInstaller's stock hooks.
# -*- mode: python -*-

import os
import sys
from pathlib import Path

from PyInstaller.utils.hooks import collect_submodules

ROOT = Path(SPECPATH).resolve().parent  # noqa: F821 (SPECPATH is set by PyInstaller)
PACKAGING = ROOT / "packaging"

# Qt modules the app never imports (PySide6-Essentials ships them all). Excluding a module drops its
# extension, its Qt shared libraries, its plugins and its QML files. pyqtgraph needs QtCore, QtGui,
# QtWidgets, QtOpenGL and QtOpenGLWidgets (its plot widgets can draw through OpenGL) and QtSvg (its SVG
# export): those stay. QtTest is imported by pyqtgraph only inside a try.
QT_EXCLUDES = [
    "PySide6." + name
    for name in (
        "QtConcurrent", "QtDBus", "QtDesigner", "QtHelp", "QtLabsStyleKit", "QtNetwork", "QtPrintSupport",
        "QtQml", "QtQmlFeatures", "QtQuick", "QtQuickControls2", "QtQuickTest", "QtQuickWidgets", "QtSql",
        "QtSvgWidgets", "QtTest", "QtUiTools", "QtXml",
        # Not in PySide6-Essentials; listed so that a venv with the Addons wheel still builds lean.
        "Qt3DAnimation", "Qt3DCore", "Qt3DExtras", "Qt3DInput", "Qt3DLogic", "Qt3DRender", "QtBluetooth",
        "QtCharts", "QtDataVisualization", "QtGraphs", "QtGraphsWidgets", "QtHttpServer", "QtLocation",
        "QtMultimedia", "QtMultimediaWidgets", "QtNetworkAuth", "QtNfc", "QtPdf", "QtPdfWidgets",
        "QtPositioning", "QtQuick3D", "QtRemoteObjects", "QtScxml", "QtSensors", "QtSerialBus",
        "QtSerialPort", "QtSpatialAudio", "QtStateMachine", "QtTextToSpeech", "QtWebChannel",
        "QtWebEngineCore", "QtWebEngineQuick", "QtWebEngineWidgets", "QtWebSockets", "QtWebView",
    )
]
# Other Qt bindings (only one may be bundled), pyqtgraph's parts the app does not use (3D needs
# PyOpenGL, the notebook widget jupyter_rfb, the examples a running QApplication), and tools and tests.
OTHER_EXCLUDES = [
    "PyQt5", "PyQt6", "PySide2",
    "pyqtgraph.examples", "pyqtgraph.opengl", "pyqtgraph.jupyter",
    "tkinter", "_tkinter", "turtle", "turtledemo", "idlelib", "lib2to3", "pydoc_data",
    "pytest", "_pytest", "hypothesis", "pytestqt", "IPython", "matplotlib", "scipy", "pandas",
    "setuptools", "pkg_resources", "pip", "distutils",
    "numpy.f2py", "numpy.tests", "PIL.ImageTk", "PIL.ImageQt",
]

a = Analysis(
    [str(PACKAGING / "entry_gui.py"), str(PACKAGING / "entry_cli.py")],
    pathex=[str(ROOT)],
    binaries=[],
    # resources_dir() finds them at sys._MEIPASS/resources: the example project, icons.
    datas=[(str(ROOT / "resources"), "resources")],
    # Every module of the package, also the ones only imported inside functions (the app, the export).
    hiddenimports=collect_submodules("planner_gui"),
    hookspath=[],
    hooksconfig={},
    runtime_hooks=[],
    excludes=QT_EXCLUDES + OTHER_EXCLUDES,
    noarchive=False,
    optimize=0,  # not 1 or 2: numpy and pyqtgraph rely on asserts and docstrings
)


def _unused(dest: str) -> bool:
    """Files the stock hooks collect that a desktop app on a laptop never loads."""
    parts = Path(dest).parts
    if "plugins" in parts:
        plugin = parts[parts.index("plugins") + 1 :]
        if plugin and plugin[0] in ("egldeviceintegrations", "generic", "networkinformation", "tls",
                                   "printsupport", "sqldrivers", "qmltooling", "designer"):
            return True
        if plugin[:1] == ("platforms",) and len(plugin) > 1 and any(
            key in plugin[1] for key in ("eglfs", "linuxfb", "vnc", "vkkhrdisplay", "minimalegl")
        ):
            return True
    name = parts[-1]
    return name.startswith(("libQt6EglFS", "libQt6EglFs"))


a.binaries = [entry for entry in a.binaries if not _unused(entry[0])]
a.datas = [entry for entry in a.datas if not _unused(entry[0])]

pyz = PYZ(a.pure)

# Each program runs only its own entry script (after the runtime hooks); Analysis lists both.
gui_scripts = [entry for entry in a.scripts if entry[0] != "entry_cli"]
cli_scripts = [entry for entry in a.scripts if entry[0] != "entry_gui"]

_icon_dir = ROOT / "resources" / "icons"
_icon = None
if sys.platform == "win32" and (_icon_dir / "planner-gui.ico").is_file():
    _icon = str(_icon_dir / "planner-gui.ico")
elif sys.platform == "darwin" and (_icon_dir / "planner-gui.icns").is_file():
    _icon = str(_icon_dir / "planner-gui.icns")

exe_gui = EXE(
    pyz,
    gui_scripts,
    [],
    exclude_binaries=True,
    name="planner-gui",
    debug=False,
    strip=False,
    upx=False,
    console=False,  # windowed: no console window on Windows, an app-style launch on macOS
    icon=_icon,
)
exe_cli = EXE(
    pyz,
    cli_scripts,
    [],
    exclude_binaries=True,
    name="planner-gui-cli",
    debug=False,
    strip=False,
    upx=False,
    console=True,
    icon=_icon,
)
coll = COLLECT(
    exe_gui,
    exe_cli,
    a.binaries,
    a.datas,
    strip=False,
    upx=False,
    name="planner-gui",
)
