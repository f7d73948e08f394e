"""tether: connectivity-preserving robot swarms (Cezayirli & Kerestecioglu) over Eclipse Zenoh."""

__version__ = "0.1.0"
