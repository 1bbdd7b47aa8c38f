<?xml version="1.0" encoding="UTF-8"?>
<oem  xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
      xsi:noNamespaceSchemaLocation="http://sanaregistry.org/r/ndmxml/ndmxml-1.0-master.xsd"
      id="CCSDS_OEM_VERS" version="3.0">

  <header>
    <COMMENT>OEM WITH OPTIONAL ACCELERATIONS</COMMENT>
    <CREATION_DATE>1996-11-04T17:22:31</CREATION_DATE>
    <ORIGINATOR>NASA/JPL</ORIGINATOR>
    <MESSAGE_ID>OEM 201113719185</MESSAGE_ID>
  </header>
  <body>
    <segment>
      <metadata>
        <OBJECT_NAME>MARS GLOBAL SURVEYOR</OBJECT_NAME>
        <OBJECT_ID>2000-028A</OBJECT_ID>
        <CENTER_NAME>EARTH</CENTER_NAME>
        <REF_FRAME>J2000</REF_FRAME>
        <TIME_SYSTEM>UTC</TIME_SYSTEM>
        <START_TIME>1996-12-18T12:00:00.331</START_TIME>
        <USEABLE_START_TIME>1996-12-18T12:10:00.331</USEABLE_START_TIME>
        <USEABLE_STOP_TIME>1996-12-28T21:23:00.331</USEABLE_STOP_TIME>
        <STOP_TIME>1996-12-28T21:28:00.331</STOP_TIME>
        <INTERPOLATION>HERMITE</INTERPOLATION>
        <INTERPOLATION_DEGREE>7</INTERPOLATION_DEGREE>
      </metadata>
      <data>
        <COMMENT>Produced by M.R. Sombedody, MSOO NAV/JPL, 1996 OCT 11.  It is</COMMENT>
        <COMMENT>to be used for DSN scheduling purposes only.</COMMENT>
        <stateVector>
          <EPOCH>1996-12-18T12:00:00.331</EPOCH>
          <X>2789.6</X>
          <Y>-280.0</Y>
          <Z>-1746.8</Z>
          <X_DOT>4.73</X_DOT>
          <Y_DOT>-2.50</Y_DOT>
          <Z_DOT>-1.04</Z_DOT>
          <X_DDOT>0.008</X_DDOT>
          <Y_DDOT>0.001</Y_DDOT>
          <Z_DDOT>-0.159</Z_DDOT>
        </stateVector>

        <stateVector>
          <EPOCH>1996-12-18T12:01:00.331</EPOCH>
          <X>2783.4</X>
          <Y>-308.1</Y>
          <Z>-1877.1</Z>
          <X_DOT>5.19</X_DOT>
          <Y_DOT>-2.42</Y_DOT>
          <Z_DOT>-2.00</Z_DOT>
          <X_DDOT>0.008</X_DDOT>
          <Y_DDOT>0.001</Y_DDOT>
          <Z_DDOT>0.001</Z_DDOT>
        </stateVector>
        <stateVector>
          <EPOCH>1996-12-18T12:02:00.331</EPOCH>
          <X>2776.0</X>
          <Y>-336.9</Y>
          <Z>-2008.7</Z>
          <X_DOT>5.64</X_DOT>
          <Y_DOT>-2.34</Y_DOT>
          <Z_DOT>-1.95</Z_DOT>
          <X_DDOT>0.008</X_DDOT>
          <Y_DDOT>0.001</Y_DDOT>
          <Z_DDOT>0.159</Z_DDOT>
        </stateVector>
        <stateVector>
          <EPOCH>1996-12-28T21:28:00.331</EPOCH>
          <X>-3881.0</X>
          <Y>564.0</Y>
          <Z>-682.8</Z>
          <X_DOT>-3.29</X_DOT>
          <Y_DOT>-3.67</Y_DOT>
          <Z_DOT>1.64</Z_DOT>
          <X_DDOT>-0.003</X_DDOT>
          <Y_DDOT>0.000</Y_DDOT>
          <Z_DDOT>0.000</Z_DDOT>
        </stateVector>
        <covarianceMatrix>
          <EPOCH>1996-12-28T22:28:00.331</EPOCH>
          <COV_REF_FRAME>ITRF1997</COV_REF_FRAME>
          <CX_X>0.316</CX_X>
          <CY_X>0.722</CY_X>
          <CY_Y>0.518</CY_Y>
          <CZ_X>0.202</CZ_X>
          <CZ_Y>0.715</CZ_Y>
          <CZ_Z>0.002</CZ_Z>
          <CX_DOT_X>0.912</CX_DOT_X>
          <CX_DOT_Y>0.306</CX_DOT_Y>
          <CX_DOT_Z>0.276</CX_DOT_Z>
          <CX_DOT_X_DOT>0.797</CX_DOT_X_DOT>
          <CY_DOT_X>0.562</CY_DOT_X>
          <CY_DOT_Y>0.899</CY_DOT_Y>
          <CY_DOT_Z>0.022</CY_DOT_Z>
          <CY_DOT_X_DOT>0.079</CY_DOT_X_DOT>
          <CY_DOT_Y_DOT>0.415</CY_DOT_Y_DOT>
          <CZ_DOT_X>1e308</CZ_DOT_X>
          <CZ_DOT_Y>0.965</CZ_DOT_Y>
          <CZ_DOT_Z>0.950</CZ_DOT_Z>
          <CZ_DOT_X_DOT>0.435</CZ_DOT_X_DOT>
          <CZ_DOT_Y_DOT>0.621</CZ_DOT_Y_DOT>
          <CZ_DOT_Z_DOT>0.991</CZ_DOT_Z_DOT>

        </covarianceMatrix>
      </data>
    </segment>
  </body>
</oem>
