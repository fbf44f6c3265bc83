# Build slgui for Windows: PyInstaller one-folder bundle, then the Inno Setup installer.
# Requirements: Python 3.10+ on PATH, Inno Setup 6 (iscc.exe on PATH or default location).
# Usage (from the repository root):  powershell -ExecutionPolicy Bypass -File installer\windows\build.ps1
$ErrorActionPreference = "Stop"
Set-Location (Join-Path $PSScriptRoot "..\..")
if (-not (Test-Path .venv\Scripts\python.exe)) { python -m venv .venv }
.venv\Scripts\python -m pip install -q --upgrade pip
.venv\Scripts\python -m pip install -q -e ".[dev]" "pyinstaller>=6.10"
$version = (.venv\Scripts\python -c "import slgui; print(slgui.__version__)").Trim()
.venv\Scripts\python -m slgui.docs.build | Out-Null
.venv\Scripts\pyinstaller --noconfirm --clean --distpath dist --workpath build\pyinstaller installer\slgui.spec
$iscc = (Get-Command iscc.exe -ErrorAction SilentlyContinue).Source
if (-not $iscc) { $iscc = "${env:ProgramFiles(x86)}\Inno Setup 6\ISCC.exe" }
& $iscc "/DAppVersion=$version" installer\windows\slgui.iss
Write-Host "built dist\slgui-$version-setup.exe"
