; Inno Setup 6 script for slgui on Windows (64-bit).
; Build the PyInstaller folder first (installer\windows\build.ps1 does both), then:
;   iscc /DAppVersion=0.1.0 installer\windows\slgui.iss
; Produces dist\slgui-<version>-setup.exe with a start-menu entry, an uninstaller and an
; optional GenTL producer path (GENICAM_GENTL64_PATH) for GenICam cameras.

#ifndef AppVersion
  #define AppVersion "0.0.0"
#endif

[Setup]
AppId={{6F1D2C1E-8B3A-4C7F-9B1E-51A6C0DE2014}
AppName=slgui
AppVersion={#AppVersion}
AppPublisher=slgui developers
AppComments=Structured-light 3D metrology workstation
DefaultDirName={autopf}\slgui
DefaultGroupName=slgui
OutputDir=..\..\dist
OutputBaseFilename=slgui-{#AppVersion}-setup
Compression=lzma2
SolidCompression=yes
ArchitecturesAllowed=x64compatible
ArchitecturesInstallIn64BitMode=x64compatible
PrivilegesRequiredOverridesAllowed=dialog
ChangesEnvironment=yes
UninstallDisplayIcon={app}\slgui.exe
WizardStyle=modern

[Tasks]
Name: "desktopicon"; Description: "Create a &desktop shortcut"; GroupDescription: "Shortcuts:"; Flags: unchecked
Name: "gentl"; Description: "Set the GenTL producer path for GenICam cameras (GENICAM_GENTL64_PATH)"; GroupDescription: "Cameras:"; Flags: unchecked

[Files]
Source: "..\..\dist\slgui\*"; DestDir: "{app}"; Flags: ignoreversion recursesubdirs createallsubdirs

[Icons]
Name: "{group}\slgui"; Filename: "{app}\slgui.exe"; Comment: "Structured-light 3D metrology"
Name: "{group}\slgui documentation"; Filename: "{app}\_internal\slgui_resources\docs"
Name: "{group}\Uninstall slgui"; Filename: "{uninstallexe}"
Name: "{autodesktop}\slgui"; Filename: "{app}\slgui.exe"; Tasks: desktopicon

[Registry]
; per-user environment variable, written only when the task is chosen
Root: HKCU; Subkey: "Environment"; ValueType: expandsz; ValueName: "GENICAM_GENTL64_PATH"; \
    ValueData: "{code:GetGenTLPath}"; Tasks: gentl; Flags: preservestringtype uninsdeletevalue

[Run]
Filename: "{app}\slgui.exe"; Description: "Start slgui on the digital twin"; Flags: nowait postinstall skipifsilent

[Code]
var
  GenTLPage: TInputDirWizardPage;

procedure InitializeWizard;
begin
  GenTLPage := CreateInputDirPage(wpSelectTasks, 'GenTL producer',
    'Where is your camera vendor''s GenTL producer (.cti)?',
    'slgui finds GenICam cameras through the GenTL producer installed with the camera''s SDK ' +
    '(for example the folder holding the vendor''s .cti file).', False, '');
  GenTLPage.Add('');
  GenTLPage.Values[0] := GetEnv('GENICAM_GENTL64_PATH');
end;

function ShouldSkipPage(PageID: Integer): Boolean;
begin
  Result := (PageID = GenTLPage.ID) and not WizardIsTaskSelected('gentl');
end;

function GetGenTLPath(Param: String): String;
begin
  Result := GenTLPage.Values[0];
end;
