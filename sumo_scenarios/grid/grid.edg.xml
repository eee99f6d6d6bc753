<?xml version="1.0" encoding="UTF-8"?>
<!-- Two lanes each way (four per road), 13.89 m/s (50 km/h) urban limit, as the bundled
     intersection. A2B runs from node A to node B. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="C2E" from="C" to="E" numLanes="2" speed="13.89"/>
    <edge id="E2C" from="E" to="C" numLanes="2" speed="13.89"/>
    <edge id="C2N" from="C" to="N" numLanes="2" speed="13.89"/>
    <edge id="N2C" from="N" to="C" numLanes="2" speed="13.89"/>
    <edge id="E2NE" from="E" to="NE" numLanes="2" speed="13.89"/>
    <edge id="NE2E" from="NE" to="E" numLanes="2" speed="13.89"/>
    <edge id="E_e2E" from="E_e" to="E" numLanes="2" speed="13.89"/>
    <edge id="E2E_e" from="E" to="E_e" numLanes="2" speed="13.89"/>
    <edge id="N2NE" from="N" to="NE" numLanes="2" speed="13.89"/>
    <edge id="NE2N" from="NE" to="N" numLanes="2" speed="13.89"/>
    <edge id="NE_e2NE" from="NE_e" to="NE" numLanes="2" speed="13.89"/>
    <edge id="NE2NE_e" from="NE" to="NE_e" numLanes="2" speed="13.89"/>
    <edge id="NE_n2NE" from="NE_n" to="NE" numLanes="2" speed="13.89"/>
    <edge id="NE2NE_n" from="NE" to="NE_n" numLanes="2" speed="13.89"/>
    <edge id="NW2N" from="NW" to="N" numLanes="2" speed="13.89"/>
    <edge id="N2NW" from="N" to="NW" numLanes="2" speed="13.89"/>
    <edge id="NW_n2NW" from="NW_n" to="NW" numLanes="2" speed="13.89"/>
    <edge id="NW2NW_n" from="NW" to="NW_n" numLanes="2" speed="13.89"/>
    <edge id="NW_w2NW" from="NW_w" to="NW" numLanes="2" speed="13.89"/>
    <edge id="NW2NW_w" from="NW" to="NW_w" numLanes="2" speed="13.89"/>
    <edge id="N_n2N" from="N_n" to="N" numLanes="2" speed="13.89"/>
    <edge id="N2N_n" from="N" to="N_n" numLanes="2" speed="13.89"/>
    <edge id="S2C" from="S" to="C" numLanes="2" speed="13.89"/>
    <edge id="C2S" from="C" to="S" numLanes="2" speed="13.89"/>
    <edge id="S2SE" from="S" to="SE" numLanes="2" speed="13.89"/>
    <edge id="SE2S" from="SE" to="S" numLanes="2" speed="13.89"/>
    <edge id="SE2E" from="SE" to="E" numLanes="2" speed="13.89"/>
    <edge id="E2SE" from="E" to="SE" numLanes="2" speed="13.89"/>
    <edge id="SE_e2SE" from="SE_e" to="SE" numLanes="2" speed="13.89"/>
    <edge id="SE2SE_e" from="SE" to="SE_e" numLanes="2" speed="13.89"/>
    <edge id="SE_s2SE" from="SE_s" to="SE" numLanes="2" speed="13.89"/>
    <edge id="SE2SE_s" from="SE" to="SE_s" numLanes="2" speed="13.89"/>
    <edge id="SW2S" from="SW" to="S" numLanes="2" speed="13.89"/>
    <edge id="S2SW" from="S" to="SW" numLanes="2" speed="13.89"/>
    <edge id="SW2W" from="SW" to="W" numLanes="2" speed="13.89"/>
    <edge id="W2SW" from="W" to="SW" numLanes="2" speed="13.89"/>
    <edge id="SW_s2SW" from="SW_s" to="SW" numLanes="2" speed="13.89"/>
    <edge id="SW2SW_s" from="SW" to="SW_s" numLanes="2" speed="13.89"/>
    <edge id="SW_w2SW" from="SW_w" to="SW" numLanes="2" speed="13.89"/>
    <edge id="SW2SW_w" from="SW" to="SW_w" numLanes="2" speed="13.89"/>
    <edge id="S_s2S" from="S_s" to="S" numLanes="2" speed="13.89"/>
    <edge id="S2S_s" from="S" to="S_s" numLanes="2" speed="13.89"/>
    <edge id="W2C" from="W" to="C" numLanes="2" speed="13.89"/>
    <edge id="C2W" from="C" to="W" numLanes="2" speed="13.89"/>
    <edge id="W2NW" from="W" to="NW" numLanes="2" speed="13.89"/>
    <edge id="NW2W" from="NW" to="W" numLanes="2" speed="13.89"/>
    <edge id="W_w2W" from="W_w" to="W" numLanes="2" speed="13.89"/>
    <edge id="W2W_w" from="W" to="W_w" numLanes="2" speed="13.89"/>
</edges>
