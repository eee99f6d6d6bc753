<?xml version="1.0" encoding="UTF-8"?>
<!-- 3 x 3 signalised crossings 200 m apart, C at the origin, named by compass (C, N, NE,
     E, ...); a dead end 150 m beyond each outer approach, named after its crossing and side
     (NW_n: north of NW). -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C" x="0.00" y="0.00" type="traffic_light"/>
    <node id="E" x="200.00" y="0.00" type="traffic_light"/>
    <node id="N" x="0.00" y="200.00" type="traffic_light"/>
    <node id="NE" x="200.00" y="200.00" type="traffic_light"/>
    <node id="NW" x="-200.00" y="200.00" type="traffic_light"/>
    <node id="S" x="0.00" y="-200.00" type="traffic_light"/>
    <node id="SE" x="200.00" y="-200.00" type="traffic_light"/>
    <node id="SW" x="-200.00" y="-200.00" type="traffic_light"/>
    <node id="W" x="-200.00" y="0.00" type="traffic_light"/>
    <node id="E_e" x="350.00" y="0.00" type="dead_end"/>
    <node id="N_n" x="0.00" y="350.00" type="dead_end"/>
    <node id="NE_n" x="200.00" y="350.00" type="dead_end"/>
    <node id="NE_e" x="350.00" y="200.00" type="dead_end"/>
    <node id="NW_n" x="-200.00" y="350.00" type="dead_end"/>
    <node id="NW_w" x="-350.00" y="200.00" type="dead_end"/>
    <node id="S_s" x="0.00" y="-350.00" type="dead_end"/>
    <node id="SE_e" x="350.00" y="-200.00" type="dead_end"/>
    <node id="SE_s" x="200.00" y="-350.00" type="dead_end"/>
    <node id="SW_s" x="-200.00" y="-350.00" type="dead_end"/>
    <node id="SW_w" x="-350.00" y="-200.00" type="dead_end"/>
    <node id="W_w" x="-350.00" y="0.00" type="dead_end"/>
</nodes>
