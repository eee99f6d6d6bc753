<?xml version="1.0" encoding="UTF-8"?>
<!-- Corner blocks of the crossing, one closed polygon each, SUMO/net coordinates [m].
     Inner corners stand 3.6 m (a sidewalk) back from the carriageway edge (|x|, |y| = 6.4 m),
     so they block the line of sight between vehicles on neighbouring approaches.
     param "height" is the roof height above ground [m] (LiDAR prisms). -->
<additional xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/additional_file.xsd">
    <poly id="building_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,10.00 85.00,10.00 85.00,70.00 10.00,70.00 10.00,10.00">
        <param key="height" value="15.0"/>
    </poly>
    <poly id="building_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,10.00 -10.00,90.00 -80.00,90.00 -80.00,10.00 -10.00,10.00">
        <param key="height" value="18.0"/>
    </poly>
    <poly id="building_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-10.00,-10.00 -90.00,-10.00 -90.00,-75.00 -10.00,-75.00 -10.00,-10.00">
        <param key="height" value="12.0"/>
    </poly>
    <poly id="building_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="10.00,-10.00 10.00,-85.00 70.00,-85.00 70.00,-10.00 10.00,-10.00">
        <param key="height" value="20.0"/>
    </poly>
</additional>
