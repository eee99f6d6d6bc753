<?xml version="1.0" encoding="UTF-8"?>
<!-- One building at each corner of every crossing, SUMO/net coordinates [m]: inner corner
     10 m from the crossing centre on both axes (3.6 m behind the carriageway edge, as at the
     bundled intersection), 70 m x 70 m, so a 60 m gap is left mid-block between the buildings
     of neighbouring crossings. param "height" is the roof height above ground [m]. -->
<additional xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/additional_file.xsd">
    <poly id="building_C_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,10.00 80.00,10.00 80.00,80.00 10.00,80.00 10.00,10.00">
        <param key="height" value="15.0"/>
    </poly>
    <poly id="building_C_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,10.00 -80.00,10.00 -80.00,80.00 -10.00,80.00 -10.00,10.00">
        <param key="height" value="18.0"/>
    </poly>
    <poly id="building_C_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,-10.00 -80.00,-10.00 -80.00,-80.00 -10.00,-80.00 -10.00,-10.00">
        <param key="height" value="12.0"/>
    </poly>
    <poly id="building_C_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,-10.00 80.00,-10.00 80.00,-80.00 10.00,-80.00 10.00,-10.00">
        <param key="height" value="20.0"/>
    </poly>
    <poly id="building_E_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,10.00 280.00,10.00 280.00,80.00 210.00,80.00 210.00,10.00">
        <param key="height" value="14.0"/>
    </poly>
    <poly id="building_E_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,10.00 120.00,10.00 120.00,80.00 190.00,80.00 190.00,10.00">
        <param key="height" value="16.0"/>
    </poly>
    <poly id="building_E_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,-10.00 120.00,-10.00 120.00,-80.00 190.00,-80.00 190.00,-10.00">
        <param key="height" value="22.0"/>
    </poly>
    <poly id="building_E_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,-10.00 280.00,-10.00 280.00,-80.00 210.00,-80.00 210.00,-10.00">
        <param key="height" value="13.0"/>
    </poly>
    <poly id="building_N_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,210.00 80.00,210.00 80.00,280.00 10.00,280.00 10.00,210.00">
        <param key="height" value="17.0"/>
    </poly>
    <poly id="building_N_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,210.00 -80.00,210.00 -80.00,280.00 -10.00,280.00 -10.00,210.00">
        <param key="height" value="15.0"/>
    </poly>
    <poly id="building_N_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,190.00 -80.00,190.00 -80.00,120.00 -10.00,120.00 -10.00,190.00">
        <param key="height" value="18.0"/>
    </poly>
    <poly id="building_N_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,190.00 80.00,190.00 80.00,120.00 10.00,120.00 10.00,190.00">
        <param key="height" value="12.0"/>
    </poly>
    <poly id="building_NE_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,210.00 280.00,210.00 280.00,280.00 210.00,280.00 210.00,210.00">
        <param key="height" value="20.0"/>
    </poly>
    <poly id="building_NE_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,210.00 120.00,210.00 120.00,280.00 190.00,280.00 190.00,210.00">
        <param key="height" value="14.0"/>
    </poly>
    <poly id="building_NE_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,190.00 120.00,190.00 120.00,120.00 190.00,120.00 190.00,190.00">
        <param key="height" value="16.0"/>
    </poly>
    <poly id="building_NE_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,190.00 280.00,190.00 280.00,120.00 210.00,120.00 210.00,190.00">
        <param key="height" value="22.0"/>
    </poly>
    <poly id="building_NW_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,210.00 -120.00,210.00 -120.00,280.00 -190.00,280.00 -190.00,210.00">
        <param key="height" value="13.0"/>
    </poly>
    <poly id="building_NW_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,210.00 -280.00,210.00 -280.00,280.00 -210.00,280.00 -210.00,210.00">
        <param key="height" value="17.0"/>
    </poly>
    <poly id="building_NW_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,190.00 -280.00,190.00 -280.00,120.00 -210.00,120.00 -210.00,190.00">
        <param key="height" value="15.0"/>
    </poly>
    <poly id="building_NW_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,190.00 -120.00,190.00 -120.00,120.00 -190.00,120.00 -190.00,190.00">
        <param key="height" value="18.0"/>
    </poly>
    <poly id="building_S_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,-190.00 80.00,-190.00 80.00,-120.00 10.00,-120.00 10.00,-190.00">
        <param key="height" value="12.0"/>
    </poly>
    <poly id="building_S_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,-190.00 -80.00,-190.00 -80.00,-120.00 -10.00,-120.00 -10.00,-190.00">
        <param key="height" value="20.0"/>
    </poly>
    <poly id="building_S_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,-210.00 -80.00,-210.00 -80.00,-280.00 -10.00,-280.00 -10.00,-210.00">
        <param key="height" value="14.0"/>
    </poly>
    <poly id="building_S_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,-210.00 80.00,-210.00 80.00,-280.00 10.00,-280.00 10.00,-210.00">
        <param key="height" value="16.0"/>
    </poly>
    <poly id="building_SE_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,-190.00 280.00,-190.00 280.00,-120.00 210.00,-120.00 210.00,-190.00">
        <param key="height" value="22.0"/>
    </poly>
    <poly id="building_SE_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,-190.00 120.00,-190.00 120.00,-120.00 190.00,-120.00 190.00,-190.00">
        <param key="height" value="13.0"/>
    </poly>
    <poly id="building_SE_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="190.00,-210.00 120.00,-210.00 120.00,-280.00 190.00,-280.00 190.00,-210.00">
        <param key="height" value="17.0"/>
    </poly>
    <poly id="building_SE_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="210.00,-210.00 280.00,-210.00 280.00,-280.00 210.00,-280.00 210.00,-210.00">
        <param key="height" value="15.0"/>
    </poly>
    <poly id="building_SW_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,-190.00 -120.00,-190.00 -120.00,-120.00 -190.00,-120.00 -190.00,-190.00">
        <param key="height" value="18.0"/>
    </poly>
    <poly id="building_SW_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,-190.00 -280.00,-190.00 -280.00,-120.00 -210.00,-120.00 -210.00,-190.00">
        <param key="height" value="12.0"/>
    </poly>
    <poly id="building_SW_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,-210.00 -280.00,-210.00 -280.00,-280.00 -210.00,-280.00 -210.00,-210.00">
        <param key="height" value="20.0"/>
    </poly>
    <poly id="building_SW_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,-210.00 -120.00,-210.00 -120.00,-280.00 -190.00,-280.00 -190.00,-210.00">
        <param key="height" value="14.0"/>
    </poly>
    <poly id="building_W_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,10.00 -120.00,10.00 -120.00,80.00 -190.00,80.00 -190.00,10.00">
        <param key="height" value="16.0"/>
    </poly>
    <poly id="building_W_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,10.00 -280.00,10.00 -280.00,80.00 -210.00,80.00 -210.00,10.00">
        <param key="height" value="22.0"/>
    </poly>
    <poly id="building_W_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-210.00,-10.00 -280.00,-10.00 -280.00,-80.00 -210.00,-80.00 -210.00,-10.00">
        <param key="height" value="13.0"/>
    </poly>
    <poly id="building_W_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="-190.00,-10.00 -120.00,-10.00 -120.00,-80.00 -190.00,-80.00 -190.00,-10.00">
        <param key="height" value="17.0"/>
    </poly>
</additional>
