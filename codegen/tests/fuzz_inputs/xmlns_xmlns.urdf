<!-- Regression (found by the urdf_import fuzz target): RustyXML, under urdf-rs, panicked with
     "No namespace prefix bound" re-serializing a root element that declares xmlns:xmlns. -->
<robot xmlns:xmlns=">"></robot>
