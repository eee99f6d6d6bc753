<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-17T04:46:13.908439+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="grid.nod.xml"/>
        <edge-files value="grid.edg.xml"/>
    </input>

    <output>
        <output-file value="grid.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
        <lefthand value="false"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-350.00,-350.00,350.00,350.00" origBoundary="-350.00,-350.00,350.00,350.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="-4.80,10.40 -5.15,7.95 -6.20,6.20 -7.95,5.15 -10.40,4.80"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="20.80" shape="-4.80,10.40 -4.80,-10.40"/>
        <lane id=":C_1_1" index="1" speed="13.89" length="20.80" shape="-1.60,10.40 -1.60,-10.40"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="9.26" length="5.01" shape="-1.60,10.40 -0.89,5.44"/>
    </edge>
    <edge id=":C_16" function="internal">
        <lane id=":C_16_0" index="0" speed="9.26" length="14.34" shape="-0.89,5.44 -0.85,5.15 1.40,1.40 5.15,-0.85 10.40,-1.60"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="6.51" length="9.03" shape="10.40,4.80 7.95,5.15 6.20,6.20 5.15,7.95 4.80,10.40"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="13.89" length="20.80" shape="10.40,4.80 -10.40,4.80"/>
        <lane id=":C_5_1" index="1" speed="13.89" length="20.80" shape="10.40,1.60 -10.40,1.60"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="9.26" length="5.01" shape="10.40,1.60 5.44,0.89"/>
    </edge>
    <edge id=":C_17" function="internal">
        <lane id=":C_17_0" index="0" speed="9.26" length="14.34" shape="5.44,0.89 5.15,0.85 1.40,-1.40 -0.85,-5.15 -1.60,-10.40"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="6.51" length="9.03" shape="4.80,-10.40 5.15,-7.95 6.20,-6.20 7.95,-5.15 10.40,-4.80"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="13.89" length="20.80" shape="4.80,-10.40 4.80,10.40"/>
        <lane id=":C_9_1" index="1" speed="13.89" length="20.80" shape="1.60,-10.40 1.60,10.40"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.26" length="5.01" shape="1.60,-10.40 0.89,-5.44"/>
    </edge>
    <edge id=":C_18" function="internal">
        <lane id=":C_18_0" index="0" speed="9.26" length="14.34" shape="0.89,-5.44 0.85,-5.15 -1.40,-1.40 -5.15,0.85 -10.40,1.60"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" speed="6.51" length="9.03" shape="-10.40,-4.80 -7.95,-5.15 -6.20,-6.20 -5.15,-7.95 -4.80,-10.40"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="13.89" length="20.80" shape="-10.40,-4.80 10.40,-4.80"/>
        <lane id=":C_13_1" index="1" speed="13.89" length="20.80" shape="-10.40,-1.60 10.40,-1.60"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="9.26" length="5.01" shape="-10.40,-1.60 -5.44,-0.89"/>
    </edge>
    <edge id=":C_19" function="internal">
        <lane id=":C_19_0" index="0" speed="9.26" length="14.34" shape="-5.44,-0.89 -5.15,-0.85 -1.40,1.40 0.85,5.15 1.60,10.40"/>
    </edge>
    <edge id=":E_0" function="internal">
        <lane id=":E_0_0" index="0" speed="6.51" length="9.03" shape="195.20,10.40 194.85,7.95 193.80,6.20 192.05,5.15 189.60,4.80"/>
    </edge>
    <edge id=":E_1" function="internal">
        <lane id=":E_1_0" index="0" speed="13.89" length="20.80" shape="195.20,10.40 195.20,-10.40"/>
        <lane id=":E_1_1" index="1" speed="13.89" length="20.80" shape="198.40,10.40 198.40,-10.40"/>
    </edge>
    <edge id=":E_3" function="internal">
        <lane id=":E_3_0" index="0" speed="9.26" length="5.01" shape="198.40,10.40 199.11,5.44"/>
    </edge>
    <edge id=":E_16" function="internal">
        <lane id=":E_16_0" index="0" speed="9.26" length="14.34" shape="199.11,5.44 199.15,5.15 201.40,1.40 205.15,-0.85 210.40,-1.60"/>
    </edge>
    <edge id=":E_4" function="internal">
        <lane id=":E_4_0" index="0" speed="6.51" length="9.03" shape="210.40,4.80 207.95,5.15 206.20,6.20 205.15,7.95 204.80,10.40"/>
    </edge>
    <edge id=":E_5" function="internal">
        <lane id=":E_5_0" index="0" speed="13.89" length="20.80" shape="210.40,4.80 189.60,4.80"/>
        <lane id=":E_5_1" index="1" speed="13.89" length="20.80" shape="210.40,1.60 189.60,1.60"/>
    </edge>
    <edge id=":E_7" function="internal">
        <lane id=":E_7_0" index="0" speed="9.26" length="5.01" shape="210.40,1.60 205.44,0.89"/>
    </edge>
    <edge id=":E_17" function="internal">
        <lane id=":E_17_0" index="0" speed="9.26" length="14.34" shape="205.44,0.89 205.15,0.85 201.40,-1.40 199.15,-5.15 198.40,-10.40"/>
    </edge>
    <edge id=":E_8" function="internal">
        <lane id=":E_8_0" index="0" speed="6.51" length="9.03" shape="204.80,-10.40 205.15,-7.95 206.20,-6.20 207.95,-5.15 210.40,-4.80"/>
    </edge>
    <edge id=":E_9" function="internal">
        <lane id=":E_9_0" index="0" speed="13.89" length="20.80" shape="204.80,-10.40 204.80,10.40"/>
        <lane id=":E_9_1" index="1" speed="13.89" length="20.80" shape="201.60,-10.40 201.60,10.40"/>
    </edge>
    <edge id=":E_11" function="internal">
        <lane id=":E_11_0" index="0" speed="9.26" length="5.01" shape="201.60,-10.40 200.89,-5.44"/>
    </edge>
    <edge id=":E_18" function="internal">
        <lane id=":E_18_0" index="0" speed="9.26" length="14.34" shape="200.89,-5.44 200.85,-5.15 198.60,-1.40 194.85,0.85 189.60,1.60"/>
    </edge>
    <edge id=":E_12" function="internal">
        <lane id=":E_12_0" index="0" speed="6.51" length="9.03" shape="189.60,-4.80 192.05,-5.15 193.80,-6.20 194.85,-7.95 195.20,-10.40"/>
    </edge>
    <edge id=":E_13" function="internal">
        <lane id=":E_13_0" index="0" speed="13.89" length="20.80" shape="189.60,-4.80 210.40,-4.80"/>
        <lane id=":E_13_1" index="1" speed="13.89" length="20.80" shape="189.60,-1.60 210.40,-1.60"/>
    </edge>
    <edge id=":E_15" function="internal">
        <lane id=":E_15_0" index="0" speed="9.26" length="5.01" shape="189.60,-1.60 194.56,-0.89"/>
    </edge>
    <edge id=":E_19" function="internal">
        <lane id=":E_19_0" index="0" speed="9.26" length="14.34" shape="194.56,-0.89 194.85,-0.85 198.60,1.40 200.85,5.15 201.60,10.40"/>
    </edge>
    <edge id=":N_0" function="internal">
        <lane id=":N_0_0" index="0" speed="6.51" length="9.03" shape="-4.80,210.40 -5.15,207.95 -6.20,206.20 -7.95,205.15 -10.40,204.80"/>
    </edge>
    <edge id=":N_1" function="internal">
        <lane id=":N_1_0" index="0" speed="13.89" length="20.80" shape="-4.80,210.40 -4.80,189.60"/>
        <lane id=":N_1_1" index="1" speed="13.89" length="20.80" shape="-1.60,210.40 -1.60,189.60"/>
    </edge>
    <edge id=":N_3" function="internal">
        <lane id=":N_3_0" index="0" speed="9.26" length="5.01" shape="-1.60,210.40 -0.89,205.44"/>
    </edge>
    <edge id=":N_16" function="internal">
        <lane id=":N_16_0" index="0" speed="9.26" length="14.34" shape="-0.89,205.44 -0.85,205.15 1.40,201.40 5.15,199.15 10.40,198.40"/>
    </edge>
    <edge id=":N_4" function="internal">
        <lane id=":N_4_0" index="0" speed="6.51" length="9.03" shape="10.40,204.80 7.95,205.15 6.20,206.20 5.15,207.95 4.80,210.40"/>
    </edge>
    <edge id=":N_5" function="internal">
        <lane id=":N_5_0" index="0" speed="13.89" length="20.80" shape="10.40,204.80 -10.40,204.80"/>
        <lane id=":N_5_1" index="1" speed="13.89" length="20.80" shape="10.40,201.60 -10.40,201.60"/>
    </edge>
    <edge id=":N_7" function="internal">
        <lane id=":N_7_0" index="0" speed="9.26" length="5.01" shape="10.40,201.60 5.44,200.89"/>
    </edge>
    <edge id=":N_17" function="internal">
        <lane id=":N_17_0" index="0" speed="9.26" length="14.34" shape="5.44,200.89 5.15,200.85 1.40,198.60 -0.85,194.85 -1.60,189.60"/>
    </edge>
    <edge id=":N_8" function="internal">
        <lane id=":N_8_0" index="0" speed="6.51" length="9.03" shape="4.80,189.60 5.15,192.05 6.20,193.80 7.95,194.85 10.40,195.20"/>
    </edge>
    <edge id=":N_9" function="internal">
        <lane id=":N_9_0" index="0" speed="13.89" length="20.80" shape="4.80,189.60 4.80,210.40"/>
        <lane id=":N_9_1" index="1" speed="13.89" length="20.80" shape="1.60,189.60 1.60,210.40"/>
    </edge>
    <edge id=":N_11" function="internal">
        <lane id=":N_11_0" index="0" speed="9.26" length="5.01" shape="1.60,189.60 0.89,194.56"/>
    </edge>
    <edge id=":N_18" function="internal">
        <lane id=":N_18_0" index="0" speed="9.26" length="14.34" shape="0.89,194.56 0.85,194.85 -1.40,198.60 -5.15,200.85 -10.40,201.60"/>
    </edge>
    <edge id=":N_12" function="internal">
        <lane id=":N_12_0" index="0" speed="6.51" length="9.03" shape="-10.40,195.20 -7.95,194.85 -6.20,193.80 -5.15,192.05 -4.80,189.60"/>
    </edge>
    <edge id=":N_13" function="internal">
        <lane id=":N_13_0" index="0" speed="13.89" length="20.80" shape="-10.40,195.20 10.40,195.20"/>
        <lane id=":N_13_1" index="1" speed="13.89" length="20.80" shape="-10.40,198.40 10.40,198.40"/>
    </edge>
    <edge id=":N_15" function="internal">
        <lane id=":N_15_0" index="0" speed="9.26" length="5.01" shape="-10.40,198.40 -5.44,199.11"/>
    </edge>
    <edge id=":N_19" function="internal">
        <lane id=":N_19_0" index="0" speed="9.26" length="14.34" shape="-5.44,199.11 -5.15,199.15 -1.40,201.40 0.85,205.15 1.60,210.40"/>
    </edge>
    <edge id=":NE_0" function="internal">
        <lane id=":NE_0_0" index="0" speed="6.51" length="9.03" shape="195.20,210.40 194.85,207.95 193.80,206.20 192.05,205.15 189.60,204.80"/>
    </edge>
    <edge id=":NE_1" function="internal">
        <lane id=":NE_1_0" index="0" speed="13.89" length="20.80" shape="195.20,210.40 195.20,189.60"/>
        <lane id=":NE_1_1" index="1" speed="13.89" length="20.80" shape="198.40,210.40 198.40,189.60"/>
    </edge>
    <edge id=":NE_3" function="internal">
        <lane id=":NE_3_0" index="0" speed="9.26" length="5.01" shape="198.40,210.40 199.11,205.44"/>
    </edge>
    <edge id=":NE_16" function="internal">
        <lane id=":NE_16_0" index="0" speed="9.26" length="14.34" shape="199.11,205.44 199.15,205.15 201.40,201.40 205.15,199.15 210.40,198.40"/>
    </edge>
    <edge id=":NE_4" function="internal">
        <lane id=":NE_4_0" index="0" speed="6.51" length="9.03" shape="210.40,204.80 207.95,205.15 206.20,206.20 205.15,207.95 204.80,210.40"/>
    </edge>
    <edge id=":NE_5" function="internal">
        <lane id=":NE_5_0" index="0" speed="13.89" length="20.80" shape="210.40,204.80 189.60,204.80"/>
        <lane id=":NE_5_1" index="1" speed="13.89" length="20.80" shape="210.40,201.60 189.60,201.60"/>
    </edge>
    <edge id=":NE_7" function="internal">
        <lane id=":NE_7_0" index="0" speed="9.26" length="5.01" shape="210.40,201.60 205.44,200.89"/>
    </edge>
    <edge id=":NE_17" function="internal">
        <lane id=":NE_17_0" index="0" speed="9.26" length="14.34" shape="205.44,200.89 205.15,200.85 201.40,198.60 199.15,194.85 198.40,189.60"/>
    </edge>
    <edge id=":NE_8" function="internal">
        <lane id=":NE_8_0" index="0" speed="6.51" length="9.03" shape="204.80,189.60 205.15,192.05 206.20,193.80 207.95,194.85 210.40,195.20"/>
    </edge>
    <edge id=":NE_9" function="internal">
        <lane id=":NE_9_0" index="0" speed="13.89" length="20.80" shape="204.80,189.60 204.80,210.40"/>
        <lane id=":NE_9_1" index="1" speed="13.89" length="20.80" shape="201.60,189.60 201.60,210.40"/>
    </edge>
    <edge id=":NE_11" function="internal">
        <lane id=":NE_11_0" index="0" speed="9.26" length="5.01" shape="201.60,189.60 200.89,194.56"/>
    </edge>
    <edge id=":NE_18" function="internal">
        <lane id=":NE_18_0" index="0" speed="9.26" length="14.34" shape="200.89,194.56 200.85,194.85 198.60,198.60 194.85,200.85 189.60,201.60"/>
    </edge>
    <edge id=":NE_12" function="internal">
        <lane id=":NE_12_0" index="0" speed="6.51" length="9.03" shape="189.60,195.20 192.05,194.85 193.80,193.80 194.85,192.05 195.20,189.60"/>
    </edge>
    <edge id=":NE_13" function="internal">
        <lane id=":NE_13_0" index="0" speed="13.89" length="20.80" shape="189.60,195.20 210.40,195.20"/>
        <lane id=":NE_13_1" index="1" speed="13.89" length="20.80" shape="189.60,198.40 210.40,198.40"/>
    </edge>
    <edge id=":NE_15" function="internal">
        <lane id=":NE_15_0" index="0" speed="9.26" length="5.01" shape="189.60,198.40 194.56,199.11"/>
    </edge>
    <edge id=":NE_19" function="internal">
        <lane id=":NE_19_0" index="0" speed="9.26" length="14.34" shape="194.56,199.11 194.85,199.15 198.60,201.40 200.85,205.15 201.60,210.40"/>
    </edge>
    <edge id=":NW_0" function="internal">
        <lane id=":NW_0_0" index="0" speed="6.51" length="9.03" shape="-204.80,210.40 -205.15,207.95 -206.20,206.20 -207.95,205.15 -210.40,204.80"/>
    </edge>
    <edge id=":NW_1" function="internal">
        <lane id=":NW_1_0" index="0" speed="13.89" length="20.80" shape="-204.80,210.40 -204.80,189.60"/>
        <lane id=":NW_1_1" index="1" speed="13.89" length="20.80" shape="-201.60,210.40 -201.60,189.60"/>
    </edge>
    <edge id=":NW_3" function="internal">
        <lane id=":NW_3_0" index="0" speed="9.26" length="5.01" shape="-201.60,210.40 -200.89,205.44"/>
    </edge>
    <edge id=":NW_16" function="internal">
        <lane id=":NW_16_0" index="0" speed="9.26" length="14.34" shape="-200.89,205.44 -200.85,205.15 -198.60,201.40 -194.85,199.15 -189.60,198.40"/>
    </edge>
    <edge id=":NW_4" function="internal">
        <lane id=":NW_4_0" index="0" speed="6.51" length="9.03" shape="-189.60,204.80 -192.05,205.15 -193.80,206.20 -194.85,207.95 -195.20,210.40"/>
    </edge>
    <edge id=":NW_5" function="internal">
        <lane id=":NW_5_0" index="0" speed="13.89" length="20.80" shape="-189.60,204.80 -210.40,204.80"/>
        <lane id=":NW_5_1" index="1" speed="13.89" length="20.80" shape="-189.60,201.60 -210.40,201.60"/>
    </edge>
    <edge id=":NW_7" function="internal">
        <lane id=":NW_7_0" index="0" speed="9.26" length="5.01" shape="-189.60,201.60 -194.56,200.89"/>
    </edge>
    <edge id=":NW_17" function="internal">
        <lane id=":NW_17_0" index="0" speed="9.26" length="14.34" shape="-194.56,200.89 -194.85,200.85 -198.60,198.60 -200.85,194.85 -201.60,189.60"/>
    </edge>
    <edge id=":NW_8" function="internal">
        <lane id=":NW_8_0" index="0" speed="6.51" length="9.03" shape="-195.20,189.60 -194.85,192.05 -193.80,193.80 -192.05,194.85 -189.60,195.20"/>
    </edge>
    <edge id=":NW_9" function="internal">
        <lane id=":NW_9_0" index="0" speed="13.89" length="20.80" shape="-195.20,189.60 -195.20,210.40"/>
        <lane id=":NW_9_1" index="1" speed="13.89" length="20.80" shape="-198.40,189.60 -198.40,210.40"/>
    </edge>
    <edge id=":NW_11" function="internal">
        <lane id=":NW_11_0" index="0" speed="9.26" length="5.01" shape="-198.40,189.60 -199.11,194.56"/>
    </edge>
    <edge id=":NW_18" function="internal">
        <lane id=":NW_18_0" index="0" speed="9.26" length="14.34" shape="-199.11,194.56 -199.15,194.85 -201.40,198.60 -205.15,200.85 -210.40,201.60"/>
    </edge>
    <edge id=":NW_12" function="internal">
        <lane id=":NW_12_0" index="0" speed="6.51" length="9.03" shape="-210.40,195.20 -207.95,194.85 -206.20,193.80 -205.15,192.05 -204.80,189.60"/>
    </edge>
    <edge id=":NW_13" function="internal">
        <lane id=":NW_13_0" index="0" speed="13.89" length="20.80" shape="-210.40,195.20 -189.60,195.20"/>
        <lane id=":NW_13_1" index="1" speed="13.89" length="20.80" shape="-210.40,198.40 -189.60,198.40"/>
    </edge>
    <edge id=":NW_15" function="internal">
        <lane id=":NW_15_0" index="0" speed="9.26" length="5.01" shape="-210.40,198.40 -205.44,199.11"/>
    </edge>
    <edge id=":NW_19" function="internal">
        <lane id=":NW_19_0" index="0" speed="9.26" length="14.34" shape="-205.44,199.11 -205.15,199.15 -201.40,201.40 -199.15,205.15 -198.40,210.40"/>
    </edge>
    <edge id=":S_0" function="internal">
        <lane id=":S_0_0" index="0" speed="6.51" length="9.03" shape="-4.80,-189.60 -5.15,-192.05 -6.20,-193.80 -7.95,-194.85 -10.40,-195.20"/>
    </edge>
    <edge id=":S_1" function="internal">
        <lane id=":S_1_0" index="0" speed="13.89" length="20.80" shape="-4.80,-189.60 -4.80,-210.40"/>
        <lane id=":S_1_1" index="1" speed="13.89" length="20.80" shape="-1.60,-189.60 -1.60,-210.40"/>
    </edge>
    <edge id=":S_3" function="internal">
        <lane id=":S_3_0" index="0" speed="9.26" length="5.01" shape="-1.60,-189.60 -0.89,-194.56"/>
    </edge>
    <edge id=":S_16" function="internal">
        <lane id=":S_16_0" index="0" speed="9.26" length="14.34" shape="-0.89,-194.56 -0.85,-194.85 1.40,-198.60 5.15,-200.85 10.40,-201.60"/>
    </edge>
    <edge id=":S_4" function="internal">
        <lane id=":S_4_0" index="0" speed="6.51" length="9.03" shape="10.40,-195.20 7.95,-194.85 6.20,-193.80 5.15,-192.05 4.80,-189.60"/>
    </edge>
    <edge id=":S_5" function="internal">
        <lane id=":S_5_0" index="0" speed="13.89" length="20.80" shape="10.40,-195.20 -10.40,-195.20"/>
        <lane id=":S_5_1" index="1" speed="13.89" length="20.80" shape="10.40,-198.40 -10.40,-198.40"/>
    </edge>
    <edge id=":S_7" function="internal">
        <lane id=":S_7_0" index="0" speed="9.26" length="5.01" shape="10.40,-198.40 5.44,-199.11"/>
    </edge>
    <edge id=":S_17" function="internal">
        <lane id=":S_17_0" index="0" speed="9.26" length="14.34" shape="5.44,-199.11 5.15,-199.15 1.40,-201.40 -0.85,-205.15 -1.60,-210.40"/>
    </edge>
    <edge id=":S_8" function="internal">
        <lane id=":S_8_0" index="0" speed="6.51" length="9.03" shape="4.80,-210.40 5.15,-207.95 6.20,-206.20 7.95,-205.15 10.40,-204.80"/>
    </edge>
    <edge id=":S_9" function="internal">
        <lane id=":S_9_0" index="0" speed="13.89" length="20.80" shape="4.80,-210.40 4.80,-189.60"/>
        <lane id=":S_9_1" index="1" speed="13.89" length="20.80" shape="1.60,-210.40 1.60,-189.60"/>
    </edge>
    <edge id=":S_11" function="internal">
        <lane id=":S_11_0" index="0" speed="9.26" length="5.01" shape="1.60,-210.40 0.89,-205.44"/>
    </edge>
    <edge id=":S_18" function="internal">
        <lane id=":S_18_0" index="0" speed="9.26" length="14.34" shape="0.89,-205.44 0.85,-205.15 -1.40,-201.40 -5.15,-199.15 -10.40,-198.40"/>
    </edge>
    <edge id=":S_12" function="internal">
        <lane id=":S_12_0" index="0" speed="6.51" length="9.03" shape="-10.40,-204.80 -7.95,-205.15 -6.20,-206.20 -5.15,-207.95 -4.80,-210.40"/>
    </edge>
    <edge id=":S_13" function="internal">
        <lane id=":S_13_0" index="0" speed="13.89" length="20.80" shape="-10.40,-204.80 10.40,-204.80"/>
        <lane id=":S_13_1" index="1" speed="13.89" length="20.80" shape="-10.40,-201.60 10.40,-201.60"/>
    </edge>
    <edge id=":S_15" function="internal">
        <lane id=":S_15_0" index="0" speed="9.26" length="5.01" shape="-10.40,-201.60 -5.44,-200.89"/>
    </edge>
    <edge id=":S_19" function="internal">
        <lane id=":S_19_0" index="0" speed="9.26" length="14.34" shape="-5.44,-200.89 -5.15,-200.85 -1.40,-198.60 0.85,-194.85 1.60,-189.60"/>
    </edge>
    <edge id=":SE_0" function="internal">
        <lane id=":SE_0_0" index="0" speed="6.51" length="9.03" shape="195.20,-189.60 194.85,-192.05 193.80,-193.80 192.05,-194.85 189.60,-195.20"/>
    </edge>
    <edge id=":SE_1" function="internal">
        <lane id=":SE_1_0" index="0" speed="13.89" length="20.80" shape="195.20,-189.60 195.20,-210.40"/>
        <lane id=":SE_1_1" index="1" speed="13.89" length="20.80" shape="198.40,-189.60 198.40,-210.40"/>
    </edge>
    <edge id=":SE_3" function="internal">
        <lane id=":SE_3_0" index="0" speed="9.26" length="5.01" shape="198.40,-189.60 199.11,-194.56"/>
    </edge>
    <edge id=":SE_16" function="internal">
        <lane id=":SE_16_0" index="0" speed="9.26" length="14.34" shape="199.11,-194.56 199.15,-194.85 201.40,-198.60 205.15,-200.85 210.40,-201.60"/>
    </edge>
    <edge id=":SE_4" function="internal">
        <lane id=":SE_4_0" index="0" speed="6.51" length="9.03" shape="210.40,-195.20 207.95,-194.85 206.20,-193.80 205.15,-192.05 204.80,-189.60"/>
    </edge>
    <edge id=":SE_5" function="internal">
        <lane id=":SE_5_0" index="0" speed="13.89" length="20.80" shape="210.40,-195.20 189.60,-195.20"/>
        <lane id=":SE_5_1" index="1" speed="13.89" length="20.80" shape="210.40,-198.40 189.60,-198.40"/>
    </edge>
    <edge id=":SE_7" function="internal">
        <lane id=":SE_7_0" index="0" speed="9.26" length="5.01" shape="210.40,-198.40 205.44,-199.11"/>
    </edge>
    <edge id=":SE_17" function="internal">
        <lane id=":SE_17_0" index="0" speed="9.26" length="14.34" shape="205.44,-199.11 205.15,-199.15 201.40,-201.40 199.15,-205.15 198.40,-210.40"/>
    </edge>
    <edge id=":SE_8" function="internal">
        <lane id=":SE_8_0" index="0" speed="6.51" length="9.03" shape="204.80,-210.40 205.15,-207.95 206.20,-206.20 207.95,-205.15 210.40,-204.80"/>
    </edge>
    <edge id=":SE_9" function="internal">
        <lane id=":SE_9_0" index="0" speed="13.89" length="20.80" shape="204.80,-210.40 204.80,-189.60"/>
        <lane id=":SE_9_1" index="1" speed="13.89" length="20.80" shape="201.60,-210.40 201.60,-189.60"/>
    </edge>
    <edge id=":SE_11" function="internal">
        <lane id=":SE_11_0" index="0" speed="9.26" length="5.01" shape="201.60,-210.40 200.89,-205.44"/>
    </edge>
    <edge id=":SE_18" function="internal">
        <lane id=":SE_18_0" index="0" speed="9.26" length="14.34" shape="200.89,-205.44 200.85,-205.15 198.60,-201.40 194.85,-199.15 189.60,-198.40"/>
    </edge>
    <edge id=":SE_12" function="internal">
        <lane id=":SE_12_0" index="0" speed="6.51" length="9.03" shape="189.60,-204.80 192.05,-205.15 193.80,-206.20 194.85,-207.95 195.20,-210.40"/>
    </edge>
    <edge id=":SE_13" function="internal">
        <lane id=":SE_13_0" index="0" speed="13.89" length="20.80" shape="189.60,-204.80 210.40,-204.80"/>
        <lane id=":SE_13_1" index="1" speed="13.89" length="20.80" shape="189.60,-201.60 210.40,-201.60"/>
    </edge>
    <edge id=":SE_15" function="internal">
        <lane id=":SE_15_0" index="0" speed="9.26" length="5.01" shape="189.60,-201.60 194.56,-200.89"/>
    </edge>
    <edge id=":SE_19" function="internal">
        <lane id=":SE_19_0" index="0" speed="9.26" length="14.34" shape="194.56,-200.89 194.85,-200.85 198.60,-198.60 200.85,-194.85 201.60,-189.60"/>
    </edge>
    <edge id=":SW_0" function="internal">
        <lane id=":SW_0_0" index="0" speed="6.51" length="9.03" shape="-204.80,-189.60 -205.15,-192.05 -206.20,-193.80 -207.95,-194.85 -210.40,-195.20"/>
    </edge>
    <edge id=":SW_1" function="internal">
        <lane id=":SW_1_0" index="0" speed="13.89" length="20.80" shape="-204.80,-189.60 -204.80,-210.40"/>
        <lane id=":SW_1_1" index="1" speed="13.89" length="20.80" shape="-201.60,-189.60 -201.60,-210.40"/>
    </edge>
    <edge id=":SW_3" function="internal">
        <lane id=":SW_3_0" index="0" speed="9.26" length="5.01" shape="-201.60,-189.60 -200.89,-194.56"/>
    </edge>
    <edge id=":SW_16" function="internal">
        <lane id=":SW_16_0" index="0" speed="9.26" length="14.34" shape="-200.89,-194.56 -200.85,-194.85 -198.60,-198.60 -194.85,-200.85 -189.60,-201.60"/>
    </edge>
    <edge id=":SW_4" function="internal">
        <lane id=":SW_4_0" index="0" speed="6.51" length="9.03" shape="-189.60,-195.20 -192.05,-194.85 -193.80,-193.80 -194.85,-192.05 -195.20,-189.60"/>
    </edge>
    <edge id=":SW_5" function="internal">
        <lane id=":SW_5_0" index="0" speed="13.89" length="20.80" shape="-189.60,-195.20 -210.40,-195.20"/>
        <lane id=":SW_5_1" index="1" speed="13.89" length="20.80" shape="-189.60,-198.40 -210.40,-198.40"/>
    </edge>
    <edge id=":SW_7" function="internal">
        <lane id=":SW_7_0" index="0" speed="9.26" length="5.01" shape="-189.60,-198.40 -194.56,-199.11"/>
    </edge>
    <edge id=":SW_17" function="internal">
        <lane id=":SW_17_0" index="0" speed="9.26" length="14.34" shape="-194.56,-199.11 -194.85,-199.15 -198.60,-201.40 -200.85,-205.15 -201.60,-210.40"/>
    </edge>
    <edge id=":SW_8" function="internal">
        <lane id=":SW_8_0" index="0" speed="6.51" length="9.03" shape="-195.20,-210.40 -194.85,-207.95 -193.80,-206.20 -192.05,-205.15 -189.60,-204.80"/>
    </edge>
    <edge id=":SW_9" function="internal">
        <lane id=":SW_9_0" index="0" speed="13.89" length="20.80" shape="-195.20,-210.40 -195.20,-189.60"/>
        <lane id=":SW_9_1" index="1" speed="13.89" length="20.80" shape="-198.40,-210.40 -198.40,-189.60"/>
    </edge>
    <edge id=":SW_11" function="internal">
        <lane id=":SW_11_0" index="0" speed="9.26" length="5.01" shape="-198.40,-210.40 -199.11,-205.44"/>
    </edge>
    <edge id=":SW_18" function="internal">
        <lane id=":SW_18_0" index="0" speed="9.26" length="14.34" shape="-199.11,-205.44 -199.15,-205.15 -201.40,-201.40 -205.15,-199.15 -210.40,-198.40"/>
    </edge>
    <edge id=":SW_12" function="internal">
        <lane id=":SW_12_0" index="0" speed="6.51" length="9.03" shape="-210.40,-204.80 -207.95,-205.15 -206.20,-206.20 -205.15,-207.95 -204.80,-210.40"/>
    </edge>
    <edge id=":SW_13" function="internal">
        <lane id=":SW_13_0" index="0" speed="13.89" length="20.80" shape="-210.40,-204.80 -189.60,-204.80"/>
        <lane id=":SW_13_1" index="1" speed="13.89" length="20.80" shape="-210.40,-201.60 -189.60,-201.60"/>
    </edge>
    <edge id=":SW_15" function="internal">
        <lane id=":SW_15_0" index="0" speed="9.26" length="5.01" shape="-210.40,-201.60 -205.44,-200.89"/>
    </edge>
    <edge id=":SW_19" function="internal">
        <lane id=":SW_19_0" index="0" speed="9.26" length="14.34" shape="-205.44,-200.89 -205.15,-200.85 -201.40,-198.60 -199.15,-194.85 -198.40,-189.60"/>
    </edge>
    <edge id=":W_0" function="internal">
        <lane id=":W_0_0" index="0" speed="6.51" length="9.03" shape="-204.80,10.40 -205.15,7.95 -206.20,6.20 -207.95,5.15 -210.40,4.80"/>
    </edge>
    <edge id=":W_1" function="internal">
        <lane id=":W_1_0" index="0" speed="13.89" length="20.80" shape="-204.80,10.40 -204.80,-10.40"/>
        <lane id=":W_1_1" index="1" speed="13.89" length="20.80" shape="-201.60,10.40 -201.60,-10.40"/>
    </edge>
    <edge id=":W_3" function="internal">
        <lane id=":W_3_0" index="0" speed="9.26" length="5.01" shape="-201.60,10.40 -200.89,5.44"/>
    </edge>
    <edge id=":W_16" function="internal">
        <lane id=":W_16_0" index="0" speed="9.26" length="14.34" shape="-200.89,5.44 -200.85,5.15 -198.60,1.40 -194.85,-0.85 -189.60,-1.60"/>
    </edge>
    <edge id=":W_4" function="internal">
        <lane id=":W_4_0" index="0" speed="6.51" length="9.03" shape="-189.60,4.80 -192.05,5.15 -193.80,6.20 -194.85,7.95 -195.20,10.40"/>
    </edge>
    <edge id=":W_5" function="internal">
        <lane id=":W_5_0" index="0" speed="13.89" length="20.80" shape="-189.60,4.80 -210.40,4.80"/>
        <lane id=":W_5_1" index="1" speed="13.89" length="20.80" shape="-189.60,1.60 -210.40,1.60"/>
    </edge>
    <edge id=":W_7" function="internal">
        <lane id=":W_7_0" index="0" speed="9.26" length="5.01" shape="-189.60,1.60 -194.56,0.89"/>
    </edge>
    <edge id=":W_17" function="internal">
        <lane id=":W_17_0" index="0" speed="9.26" length="14.34" shape="-194.56,0.89 -194.85,0.85 -198.60,-1.40 -200.85,-5.15 -201.60,-10.40"/>
    </edge>
    <edge id=":W_8" function="internal">
        <lane id=":W_8_0" index="0" speed="6.51" length="9.03" shape="-195.20,-10.40 -194.85,-7.95 -193.80,-6.20 -192.05,-5.15 -189.60,-4.80"/>
    </edge>
    <edge id=":W_9" function="internal">
        <lane id=":W_9_0" index="0" speed="13.89" length="20.80" shape="-195.20,-10.40 -195.20,10.40"/>
        <lane id=":W_9_1" index="1" speed="13.89" length="20.80" shape="-198.40,-10.40 -198.40,10.40"/>
    </edge>
    <edge id=":W_11" function="internal">
        <lane id=":W_11_0" index="0" speed="9.26" length="5.01" shape="-198.40,-10.40 -199.11,-5.44"/>
    </edge>
    <edge id=":W_18" function="internal">
        <lane id=":W_18_0" index="0" speed="9.26" length="14.34" shape="-199.11,-5.44 -199.15,-5.15 -201.40,-1.40 -205.15,0.85 -210.40,1.60"/>
    </edge>
    <edge id=":W_12" function="internal">
        <lane id=":W_12_0" index="0" speed="6.51" length="9.03" shape="-210.40,-4.80 -207.95,-5.15 -206.20,-6.20 -205.15,-7.95 -204.80,-10.40"/>
    </edge>
    <edge id=":W_13" function="internal">
        <lane id=":W_13_0" index="0" speed="13.89" length="20.80" shape="-210.40,-4.80 -189.60,-4.80"/>
        <lane id=":W_13_1" index="1" speed="13.89" length="20.80" shape="-210.40,-1.60 -189.60,-1.60"/>
    </edge>
    <edge id=":W_15" function="internal">
        <lane id=":W_15_0" index="0" speed="9.26" length="5.01" shape="-210.40,-1.60 -205.44,-0.89"/>
    </edge>
    <edge id=":W_19" function="internal">
        <lane id=":W_19_0" index="0" speed="9.26" length="14.34" shape="-205.44,-0.89 -205.15,-0.85 -201.40,1.40 -199.15,5.15 -198.40,10.40"/>
    </edge>

    <edge id="C2E" from="C" to="E" priority="-1">
        <lane id="C2E_0" index="0" speed="13.89" length="179.20" shape="10.40,-4.80 189.60,-4.80"/>
        <lane id="C2E_1" index="1" speed="13.89" length="179.20" shape="10.40,-1.60 189.60,-1.60"/>
    </edge>
    <edge id="C2N" from="C" to="N" priority="-1">
        <lane id="C2N_0" index="0" speed="13.89" length="179.20" shape="4.80,10.40 4.80,189.60"/>
        <lane id="C2N_1" index="1" speed="13.89" length="179.20" shape="1.60,10.40 1.60,189.60"/>
    </edge>
    <edge id="C2S" from="C" to="S" priority="-1">
        <lane id="C2S_0" index="0" speed="13.89" length="179.20" shape="-4.80,-10.40 -4.80,-189.60"/>
        <lane id="C2S_1" index="1" speed="13.89" length="179.20" shape="-1.60,-10.40 -1.60,-189.60"/>
    </edge>
    <edge id="C2W" from="C" to="W" priority="-1">
        <lane id="C2W_0" index="0" speed="13.89" length="179.20" shape="-10.40,4.80 -189.60,4.80"/>
        <lane id="C2W_1" index="1" speed="13.89" length="179.20" shape="-10.40,1.60 -189.60,1.60"/>
    </edge>
    <edge id="E2C" from="E" to="C" priority="-1">
        <lane id="E2C_0" index="0" speed="13.89" length="179.20" shape="189.60,4.80 10.40,4.80"/>
        <lane id="E2C_1" index="1" speed="13.89" length="179.20" shape="189.60,1.60 10.40,1.60"/>
    </edge>
    <edge id="E2E_e" from="E" to="E_e" priority="-1">
        <lane id="E2E_e_0" index="0" speed="13.89" length="139.60" shape="210.40,-4.80 350.00,-4.80"/>
        <lane id="E2E_e_1" index="1" speed="13.89" length="139.60" shape="210.40,-1.60 350.00,-1.60"/>
    </edge>
    <edge id="E2NE" from="E" to="NE" priority="-1">
        <lane id="E2NE_0" index="0" speed="13.89" length="179.20" shape="204.80,10.40 204.80,189.60"/>
        <lane id="E2NE_1" index="1" speed="13.89" length="179.20" shape="201.60,10.40 201.60,189.60"/>
    </edge>
    <edge id="E2SE" from="E" to="SE" priority="-1">
        <lane id="E2SE_0" index="0" speed="13.89" length="179.20" shape="195.20,-10.40 195.20,-189.60"/>
        <lane id="E2SE_1" index="1" speed="13.89" length="179.20" shape="198.40,-10.40 198.40,-189.60"/>
    </edge>
    <edge id="E_e2E" from="E_e" to="E" priority="-1">
        <lane id="E_e2E_0" index="0" speed="13.89" length="139.60" shape="350.00,4.80 210.40,4.80"/>
        <lane id="E_e2E_1" index="1" speed="13.89" length="139.60" shape="350.00,1.60 210.40,1.60"/>
    </edge>
    <edge id="N2C" from="N" to="C" priority="-1">
        <lane id="N2C_0" index="0" speed="13.89" length="179.20" shape="-4.80,189.60 -4.80,10.40"/>
        <lane id="N2C_1" index="1" speed="13.89" length="179.20" shape="-1.60,189.60 -1.60,10.40"/>
    </edge>
    <edge id="N2NE" from="N" to="NE" priority="-1">
        <lane id="N2NE_0" index="0" speed="13.89" length="179.20" shape="10.40,195.20 189.60,195.20"/>
        <lane id="N2NE_1" index="1" speed="13.89" length="179.20" shape="10.40,198.40 189.60,198.40"/>
    </edge>
    <edge id="N2NW" from="N" to="NW" priority="-1">
        <lane id="N2NW_0" index="0" speed="13.89" length="179.20" shape="-10.40,204.80 -189.60,204.80"/>
        <lane id="N2NW_1" index="1" speed="13.89" length="179.20" shape="-10.40,201.60 -189.60,201.60"/>
    </edge>
    <edge id="N2N_n" from="N" to="N_n" priority="-1">
        <lane id="N2N_n_0" index="0" speed="13.89" length="139.60" shape="4.80,210.40 4.80,350.00"/>
        <lane id="N2N_n_1" index="1" speed="13.89" length="139.60" shape="1.60,210.40 1.60,350.00"/>
    </edge>
    <edge id="NE2E" from="NE" to="E" priority="-1">
        <lane id="NE2E_0" index="0" speed="13.89" length="179.20" shape="195.20,189.60 195.20,10.40"/>
        <lane id="NE2E_1" index="1" speed="13.89" length="179.20" shape="198.40,189.60 198.40,10.40"/>
    </edge>
    <edge id="NE2N" from="NE" to="N" priority="-1">
        <lane id="NE2N_0" index="0" speed="13.89" length="179.20" shape="189.60,204.80 10.40,204.80"/>
        <lane id="NE2N_1" index="1" speed="13.89" length="179.20" shape="189.60,201.60 10.40,201.60"/>
    </edge>
    <edge id="NE2NE_e" from="NE" to="NE_e" priority="-1">
        <lane id="NE2NE_e_0" index="0" speed="13.89" length="139.60" shape="210.40,195.20 350.00,195.20"/>
        <lane id="NE2NE_e_1" index="1" speed="13.89" length="139.60" shape="210.40,198.40 350.00,198.40"/>
    </edge>
    <edge id="NE2NE_n" from="NE" to="NE_n" priority="-1">
        <lane id="NE2NE_n_0" index="0" speed="13.89" length="139.60" shape="204.80,210.40 204.80,350.00"/>
        <lane id="NE2NE_n_1" index="1" speed="13.89" length="139.60" shape="201.60,210.40 201.60,350.00"/>
    </edge>
    <edge id="NE_e2NE" from="NE_e" to="NE" priority="-1">
        <lane id="NE_e2NE_0" index="0" speed="13.89" length="139.60" shape="350.00,204.80 210.40,204.80"/>
        <lane id="NE_e2NE_1" index="1" speed="13.89" length="139.60" shape="350.00,201.60 210.40,201.60"/>
    </edge>
    <edge id="NE_n2NE" from="NE_n" to="NE" priority="-1">
        <lane id="NE_n2NE_0" index="0" speed="13.89" length="139.60" shape="195.20,350.00 195.20,210.40"/>
        <lane id="NE_n2NE_1" index="1" speed="13.89" length="139.60" shape="198.40,350.00 198.40,210.40"/>
    </edge>
    <edge id="NW2N" from="NW" to="N" priority="-1">
        <lane id="NW2N_0" index="0" speed="13.89" length="179.20" shape="-189.60,195.20 -10.40,195.20"/>
        <lane id="NW2N_1" index="1" speed="13.89" length="179.20" shape="-189.60,198.40 -10.40,198.40"/>
    </edge>
    <edge id="NW2NW_n" from="NW" to="NW_n" priority="-1">
        <lane id="NW2NW_n_0" index="0" speed="13.89" length="139.60" shape="-195.20,210.40 -195.20,350.00"/>
        <lane id="NW2NW_n_1" index="1" speed="13.89" length="139.60" shape="-198.40,210.40 -198.40,350.00"/>
    </edge>
    <edge id="NW2NW_w" from="NW" to="NW_w" priority="-1">
        <lane id="NW2NW_w_0" index="0" speed="13.89" length="139.60" shape="-210.40,204.80 -350.00,204.80"/>
        <lane id="NW2NW_w_1" index="1" speed="13.89" length="139.60" shape="-210.40,201.60 -350.00,201.60"/>
    </edge>
    <edge id="NW2W" from="NW" to="W" priority="-1">
        <lane id="NW2W_0" index="0" speed="13.89" length="179.20" shape="-204.80,189.60 -204.80,10.40"/>
        <lane id="NW2W_1" index="1" speed="13.89" length="179.20" shape="-201.60,189.60 -201.60,10.40"/>
    </edge>
    <edge id="NW_n2NW" from="NW_n" to="NW" priority="-1">
        <lane id="NW_n2NW_0" index="0" speed="13.89" length="139.60" shape="-204.80,350.00 -204.80,210.40"/>
        <lane id="NW_n2NW_1" index="1" speed="13.89" length="139.60" shape="-201.60,350.00 -201.60,210.40"/>
    </edge>
    <edge id="NW_w2NW" from="NW_w" to="NW" priority="-1">
        <lane id="NW_w2NW_0" index="0" speed="13.89" length="139.60" shape="-350.00,195.20 -210.40,195.20"/>
        <lane id="NW_w2NW_1" index="1" speed="13.89" length="139.60" shape="-350.00,198.40 -210.40,198.40"/>
    </edge>
    <edge id="N_n2N" from="N_n" to="N" priority="-1">
        <lane id="N_n2N_0" index="0" speed="13.89" length="139.60" shape="-4.80,350.00 -4.80,210.40"/>
        <lane id="N_n2N_1" index="1" speed="13.89" length="139.60" shape="-1.60,350.00 -1.60,210.40"/>
    </edge>
    <edge id="S2C" from="S" to="C" priority="-1">
        <lane id="S2C_0" index="0" speed="13.89" length="179.20" shape="4.80,-189.60 4.80,-10.40"/>
        <lane id="S2C_1" index="1" speed="13.89" length="179.20" shape="1.60,-189.60 1.60,-10.40"/>
    </edge>
    <edge id="S2SE" from="S" to="SE" priority="-1">
        <lane id="S2SE_0" index="0" speed="13.89" length="179.20" shape="10.40,-204.80 189.60,-204.80"/>
        <lane id="S2SE_1" index="1" speed="13.89" length="179.20" shape="10.40,-201.60 189.60,-201.60"/>
    </edge>
    <edge id="S2SW" from="S" to="SW" priority="-1">
        <lane id="S2SW_0" index="0" speed="13.89" length="179.20" shape="-10.40,-195.20 -189.60,-195.20"/>
        <lane id="S2SW_1" index="1" speed="13.89" length="179.20" shape="-10.40,-198.40 -189.60,-198.40"/>
    </edge>
    <edge id="S2S_s" from="S" to="S_s" priority="-1">
        <lane id="S2S_s_0" index="0" speed="13.89" length="139.60" shape="-4.80,-210.40 -4.80,-350.00"/>
        <lane id="S2S_s_1" index="1" speed="13.89" length="139.60" shape="-1.60,-210.40 -1.60,-350.00"/>
    </edge>
    <edge id="SE2E" from="SE" to="E" priority="-1">
        <lane id="SE2E_0" index="0" speed="13.89" length="179.20" shape="204.80,-189.60 204.80,-10.40"/>
        <lane id="SE2E_1" index="1" speed="13.89" length="179.20" shape="201.60,-189.60 201.60,-10.40"/>
    </edge>
    <edge id="SE2S" from="SE" to="S" priority="-1">
        <lane id="SE2S_0" index="0" speed="13.89" length="179.20" shape="189.60,-195.20 10.40,-195.20"/>
        <lane id="SE2S_1" index="1" speed="13.89" length="179.20" shape="189.60,-198.40 10.40,-198.40"/>
    </edge>
    <edge id="SE2SE_e" from="SE" to="SE_e" priority="-1">
        <lane id="SE2SE_e_0" index="0" speed="13.89" length="139.60" shape="210.40,-204.80 350.00,-204.80"/>
        <lane id="SE2SE_e_1" index="1" speed="13.89" length="139.60" shape="210.40,-201.60 350.00,-201.60"/>
    </edge>
    <edge id="SE2SE_s" from="SE" to="SE_s" priority="-1">
        <lane id="SE2SE_s_0" index="0" speed="13.89" length="139.60" shape="195.20,-210.40 195.20,-350.00"/>
        <lane id="SE2SE_s_1" index="1" speed="13.89" length="139.60" shape="198.40,-210.40 198.40,-350.00"/>
    </edge>
    <edge id="SE_e2SE" from="SE_e" to="SE" priority="-1">
        <lane id="SE_e2SE_0" index="0" speed="13.89" length="139.60" shape="350.00,-195.20 210.40,-195.20"/>
        <lane id="SE_e2SE_1" index="1" speed="13.89" length="139.60" shape="350.00,-198.40 210.40,-198.40"/>
    </edge>
    <edge id="SE_s2SE" from="SE_s" to="SE" priority="-1">
        <lane id="SE_s2SE_0" index="0" speed="13.89" length="139.60" shape="204.80,-350.00 204.80,-210.40"/>
        <lane id="SE_s2SE_1" index="1" speed="13.89" length="139.60" shape="201.60,-350.00 201.60,-210.40"/>
    </edge>
    <edge id="SW2S" from="SW" to="S" priority="-1">
        <lane id="SW2S_0" index="0" speed="13.89" length="179.20" shape="-189.60,-204.80 -10.40,-204.80"/>
        <lane id="SW2S_1" index="1" speed="13.89" length="179.20" shape="-189.60,-201.60 -10.40,-201.60"/>
    </edge>
    <edge id="SW2SW_s" from="SW" to="SW_s" priority="-1">
        <lane id="SW2SW_s_0" index="0" speed="13.89" length="139.60" shape="-204.80,-210.40 -204.80,-350.00"/>
        <lane id="SW2SW_s_1" index="1" speed="13.89" length="139.60" shape="-201.60,-210.40 -201.60,-350.00"/>
    </edge>
    <edge id="SW2SW_w" from="SW" to="SW_w" priority="-1">
        <lane id="SW2SW_w_0" index="0" speed="13.89" length="139.60" shape="-210.40,-195.20 -350.00,-195.20"/>
        <lane id="SW2SW_w_1" index="1" speed="13.89" length="139.60" shape="-210.40,-198.40 -350.00,-198.40"/>
    </edge>
    <edge id="SW2W" from="SW" to="W" priority="-1">
        <lane id="SW2W_0" index="0" speed="13.89" length="179.20" shape="-195.20,-189.60 -195.20,-10.40"/>
        <lane id="SW2W_1" index="1" speed="13.89" length="179.20" shape="-198.40,-189.60 -198.40,-10.40"/>
    </edge>
    <edge id="SW_s2SW" from="SW_s" to="SW" priority="-1">
        <lane id="SW_s2SW_0" index="0" speed="13.89" length="139.60" shape="-195.20,-350.00 -195.20,-210.40"/>
        <lane id="SW_s2SW_1" index="1" speed="13.89" length="139.60" shape="-198.40,-350.00 -198.40,-210.40"/>
    </edge>
    <edge id="SW_w2SW" from="SW_w" to="SW" priority="-1">
        <lane id="SW_w2SW_0" index="0" speed="13.89" length="139.60" shape="-350.00,-204.80 -210.40,-204.80"/>
        <lane id="SW_w2SW_1" index="1" speed="13.89" length="139.60" shape="-350.00,-201.60 -210.40,-201.60"/>
    </edge>
    <edge id="S_s2S" from="S_s" to="S" priority="-1">
        <lane id="S_s2S_0" index="0" speed="13.89" length="139.60" shape="4.80,-350.00 4.80,-210.40"/>
        <lane id="S_s2S_1" index="1" speed="13.89" length="139.60" shape="1.60,-350.00 1.60,-210.40"/>
    </edge>
    <edge id="W2C" from="W" to="C" priority="-1">
        <lane id="W2C_0" index="0" speed="13.89" length="179.20" shape="-189.60,-4.80 -10.40,-4.80"/>
        <lane id="W2C_1" index="1" speed="13.89" length="179.20" shape="-189.60,-1.60 -10.40,-1.60"/>
    </edge>
    <edge id="W2NW" from="W" to="NW" priority="-1">
        <lane id="W2NW_0" index="0" speed="13.89" length="179.20" shape="-195.20,10.40 -195.20,189.60"/>
        <lane id="W2NW_1" index="1" speed="13.89" length="179.20" shape="-198.40,10.40 -198.40,189.60"/>
    </edge>
    <edge id="W2SW" from="W" to="SW" priority="-1">
        <lane id="W2SW_0" index="0" speed="13.89" length="179.20" shape="-204.80,-10.40 -204.80,-189.60"/>
        <lane id="W2SW_1" index="1" speed="13.89" length="179.20" shape="-201.60,-10.40 -201.60,-189.60"/>
    </edge>
    <edge id="W2W_w" from="W" to="W_w" priority="-1">
        <lane id="W2W_w_0" index="0" speed="13.89" length="139.60" shape="-210.40,4.80 -350.00,4.80"/>
        <lane id="W2W_w_1" index="1" speed="13.89" length="139.60" shape="-210.40,1.60 -350.00,1.60"/>
    </edge>
    <edge id="W_w2W" from="W_w" to="W" priority="-1">
        <lane id="W_w2W_0" index="0" speed="13.89" length="139.60" shape="-350.00,-4.80 -210.40,-4.80"/>
        <lane id="W_w2W_1" index="1" speed="13.89" length="139.60" shape="-350.00,-1.60 -210.40,-1.60"/>
    </edge>

    <tlLogic id="C" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="E" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="N" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="NE" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="NW" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="S" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="SE" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="SW" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>
    <tlLogic id="W" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>

    <junction id="C" type="traffic_light" x="0.00" y="0.00" incLanes="N2C_0 N2C_1 E2C_0 E2C_1 S2C_0 S2C_1 W2C_0 W2C_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_16_0 :C_4_0 :C_5_0 :C_5_1 :C_17_0 :C_8_0 :C_9_0 :C_9_1 :C_18_0 :C_12_0 :C_13_0 :C_13_1 :C_19_0" shape="-6.40,10.40 6.40,10.40 6.84,8.18 7.40,7.40 8.18,6.84 9.18,6.51 10.40,6.40 10.40,-6.40 8.18,-6.84 7.40,-7.40 6.84,-8.18 6.51,-9.18 6.40,-10.40 -6.40,-10.40 -6.84,-8.18 -7.40,-7.40 -8.18,-6.84 -9.18,-6.51 -10.40,-6.40 -10.40,6.40 -8.18,6.84 -7.40,7.40 -6.84,8.18 -6.51,9.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="E" type="traffic_light" x="200.00" y="0.00" incLanes="NE2E_0 NE2E_1 E_e2E_0 E_e2E_1 SE2E_0 SE2E_1 C2E_0 C2E_1" intLanes=":E_0_0 :E_1_0 :E_1_1 :E_16_0 :E_4_0 :E_5_0 :E_5_1 :E_17_0 :E_8_0 :E_9_0 :E_9_1 :E_18_0 :E_12_0 :E_13_0 :E_13_1 :E_19_0" shape="193.60,10.40 206.40,10.40 206.84,8.18 207.40,7.40 208.18,6.84 209.18,6.51 210.40,6.40 210.40,-6.40 208.18,-6.84 207.40,-7.40 206.84,-8.18 206.51,-9.18 206.40,-10.40 193.60,-10.40 193.16,-8.18 192.60,-7.40 191.82,-6.84 190.82,-6.51 189.60,-6.40 189.60,6.40 191.82,6.84 192.60,7.40 193.16,8.18 193.49,9.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="E_e" type="dead_end" x="350.00" y="0.00" incLanes="E2E_e_0 E2E_e_1" intLanes="" shape="350.00,0.00 350.00,-6.40 350.00,0.00"/>
    <junction id="N" type="traffic_light" x="0.00" y="200.00" incLanes="N_n2N_0 N_n2N_1 NE2N_0 NE2N_1 C2N_0 C2N_1 NW2N_0 NW2N_1" intLanes=":N_0_0 :N_1_0 :N_1_1 :N_16_0 :N_4_0 :N_5_0 :N_5_1 :N_17_0 :N_8_0 :N_9_0 :N_9_1 :N_18_0 :N_12_0 :N_13_0 :N_13_1 :N_19_0" shape="-6.40,210.40 6.40,210.40 6.84,208.18 7.40,207.40 8.18,206.84 9.18,206.51 10.40,206.40 10.40,193.60 8.18,193.16 7.40,192.60 6.84,191.82 6.51,190.82 6.40,189.60 -6.40,189.60 -6.84,191.82 -7.40,192.60 -8.18,193.16 -9.18,193.49 -10.40,193.60 -10.40,206.40 -8.18,206.84 -7.40,207.40 -6.84,208.18 -6.51,209.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="NE" type="traffic_light" x="200.00" y="200.00" incLanes="NE_n2NE_0 NE_n2NE_1 NE_e2NE_0 NE_e2NE_1 E2NE_0 E2NE_1 N2NE_0 N2NE_1" intLanes=":NE_0_0 :NE_1_0 :NE_1_1 :NE_16_0 :NE_4_0 :NE_5_0 :NE_5_1 :NE_17_0 :NE_8_0 :NE_9_0 :NE_9_1 :NE_18_0 :NE_12_0 :NE_13_0 :NE_13_1 :NE_19_0" shape="193.60,210.40 206.40,210.40 206.84,208.18 207.40,207.40 208.18,206.84 209.18,206.51 210.40,206.40 210.40,193.60 208.18,193.16 207.40,192.60 206.84,191.82 206.51,190.82 206.40,189.60 193.60,189.60 193.16,191.82 192.60,192.60 191.82,193.16 190.82,193.49 189.60,193.60 189.60,206.40 191.82,206.84 192.60,207.40 193.16,208.18 193.49,209.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="NE_e" type="dead_end" x="350.00" y="200.00" incLanes="NE2NE_e_0 NE2NE_e_1" intLanes="" shape="350.00,200.00 350.00,193.60 350.00,200.00"/>
    <junction id="NE_n" type="dead_end" x="200.00" y="350.00" incLanes="NE2NE_n_0 NE2NE_n_1" intLanes="" shape="200.00,350.00 206.40,350.00 200.00,350.00"/>
    <junction id="NW" type="traffic_light" x="-200.00" y="200.00" incLanes="NW_n2NW_0 NW_n2NW_1 N2NW_0 N2NW_1 W2NW_0 W2NW_1 NW_w2NW_0 NW_w2NW_1" intLanes=":NW_0_0 :NW_1_0 :NW_1_1 :NW_16_0 :NW_4_0 :NW_5_0 :NW_5_1 :NW_17_0 :NW_8_0 :NW_9_0 :NW_9_1 :NW_18_0 :NW_12_0 :NW_13_0 :NW_13_1 :NW_19_0" shape="-206.40,210.40 -193.60,210.40 -193.16,208.18 -192.60,207.40 -191.82,206.84 -190.82,206.51 -189.60,206.40 -189.60,193.60 -191.82,193.16 -192.60,192.60 -193.16,191.82 -193.49,190.82 -193.60,189.60 -206.40,189.60 -206.84,191.82 -207.40,192.60 -208.18,193.16 -209.18,193.49 -210.40,193.60 -210.40,206.40 -208.18,206.84 -207.40,207.40 -206.84,208.18 -206.51,209.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="NW_n" type="dead_end" x="-200.00" y="350.00" incLanes="NW2NW_n_0 NW2NW_n_1" intLanes="" shape="-200.00,350.00 -193.60,350.00 -200.00,350.00"/>
    <junction id="NW_w" type="dead_end" x="-350.00" y="200.00" incLanes="NW2NW_w_0 NW2NW_w_1" intLanes="" shape="-350.00,200.00 -350.00,206.40 -350.00,200.00"/>
    <junction id="N_n" type="dead_end" x="0.00" y="350.00" incLanes="N2N_n_0 N2N_n_1" intLanes="" shape="0.00,350.00 6.40,350.00 0.00,350.00"/>
    <junction id="S" type="traffic_light" x="0.00" y="-200.00" incLanes="C2S_0 C2S_1 SE2S_0 SE2S_1 S_s2S_0 S_s2S_1 SW2S_0 SW2S_1" intLanes=":S_0_0 :S_1_0 :S_1_1 :S_16_0 :S_4_0 :S_5_0 :S_5_1 :S_17_0 :S_8_0 :S_9_0 :S_9_1 :S_18_0 :S_12_0 :S_13_0 :S_13_1 :S_19_0" shape="-6.40,-189.60 6.40,-189.60 6.84,-191.82 7.40,-192.60 8.18,-193.16 9.18,-193.49 10.40,-193.60 10.40,-206.40 8.18,-206.84 7.40,-207.40 6.84,-208.18 6.51,-209.18 6.40,-210.40 -6.40,-210.40 -6.84,-208.18 -7.40,-207.40 -8.18,-206.84 -9.18,-206.51 -10.40,-206.40 -10.40,-193.60 -8.18,-193.16 -7.40,-192.60 -6.84,-191.82 -6.51,-190.82">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="SE" type="traffic_light" x="200.00" y="-200.00" incLanes="E2SE_0 E2SE_1 SE_e2SE_0 SE_e2SE_1 SE_s2SE_0 SE_s2SE_1 S2SE_0 S2SE_1" intLanes=":SE_0_0 :SE_1_0 :SE_1_1 :SE_16_0 :SE_4_0 :SE_5_0 :SE_5_1 :SE_17_0 :SE_8_0 :SE_9_0 :SE_9_1 :SE_18_0 :SE_12_0 :SE_13_0 :SE_13_1 :SE_19_0" shape="193.60,-189.60 206.40,-189.60 206.84,-191.82 207.40,-192.60 208.18,-193.16 209.18,-193.49 210.40,-193.60 210.40,-206.40 208.18,-206.84 207.40,-207.40 206.84,-208.18 206.51,-209.18 206.40,-210.40 193.60,-210.40 193.16,-208.18 192.60,-207.40 191.82,-206.84 190.82,-206.51 189.60,-206.40 189.60,-193.60 191.82,-193.16 192.60,-192.60 193.16,-191.82 193.49,-190.82">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="SE_e" type="dead_end" x="350.00" y="-200.00" incLanes="SE2SE_e_0 SE2SE_e_1" intLanes="" shape="350.00,-200.00 350.00,-206.40 350.00,-200.00"/>
    <junction id="SE_s" type="dead_end" x="200.00" y="-350.00" incLanes="SE2SE_s_0 SE2SE_s_1" intLanes="" shape="200.00,-350.00 193.60,-350.00 200.00,-350.00"/>
    <junction id="SW" type="traffic_light" x="-200.00" y="-200.00" incLanes="W2SW_0 W2SW_1 S2SW_0 S2SW_1 SW_s2SW_0 SW_s2SW_1 SW_w2SW_0 SW_w2SW_1" intLanes=":SW_0_0 :SW_1_0 :SW_1_1 :SW_16_0 :SW_4_0 :SW_5_0 :SW_5_1 :SW_17_0 :SW_8_0 :SW_9_0 :SW_9_1 :SW_18_0 :SW_12_0 :SW_13_0 :SW_13_1 :SW_19_0" shape="-206.40,-189.60 -193.60,-189.60 -193.16,-191.82 -192.60,-192.60 -191.82,-193.16 -190.82,-193.49 -189.60,-193.60 -189.60,-206.40 -191.82,-206.84 -192.60,-207.40 -193.16,-208.18 -193.49,-209.18 -193.60,-210.40 -206.40,-210.40 -206.84,-208.18 -207.40,-207.40 -208.18,-206.84 -209.18,-206.51 -210.40,-206.40 -210.40,-193.60 -208.18,-193.16 -207.40,-192.60 -206.84,-191.82 -206.51,-190.82">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="SW_s" type="dead_end" x="-200.00" y="-350.00" incLanes="SW2SW_s_0 SW2SW_s_1" intLanes="" shape="-200.00,-350.00 -206.40,-350.00 -200.00,-350.00"/>
    <junction id="SW_w" type="dead_end" x="-350.00" y="-200.00" incLanes="SW2SW_w_0 SW2SW_w_1" intLanes="" shape="-350.00,-200.00 -350.00,-193.60 -350.00,-200.00"/>
    <junction id="S_s" type="dead_end" x="0.00" y="-350.00" incLanes="S2S_s_0 S2S_s_1" intLanes="" shape="0.00,-350.00 -6.40,-350.00 0.00,-350.00"/>
    <junction id="W" type="traffic_light" x="-200.00" y="0.00" incLanes="NW2W_0 NW2W_1 C2W_0 C2W_1 SW2W_0 SW2W_1 W_w2W_0 W_w2W_1" intLanes=":W_0_0 :W_1_0 :W_1_1 :W_16_0 :W_4_0 :W_5_0 :W_5_1 :W_17_0 :W_8_0 :W_9_0 :W_9_1 :W_18_0 :W_12_0 :W_13_0 :W_13_1 :W_19_0" shape="-206.40,10.40 -193.60,10.40 -193.16,8.18 -192.60,7.40 -191.82,6.84 -190.82,6.51 -189.60,6.40 -189.60,-6.40 -191.82,-6.84 -192.60,-7.40 -193.16,-8.18 -193.49,-9.18 -193.60,-10.40 -206.40,-10.40 -206.84,-8.18 -207.40,-7.40 -208.18,-6.84 -209.18,-6.51 -210.40,-6.40 -210.40,6.40 -208.18,6.84 -207.40,7.40 -206.84,8.18 -206.51,9.18">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="W_w" type="dead_end" x="-350.00" y="0.00" incLanes="W2W_w_0 W2W_w_1" intLanes="" shape="-350.00,0.00 -350.00,6.40 -350.00,0.00"/>

    <junction id=":C_16_0" type="internal" x="-0.89" y="5.44" incLanes=":C_3_0 S2C_0 S2C_1" intLanes=":C_5_0 :C_5_1 :C_7_0 :C_8_0 :C_9_0 :C_9_1 :C_13_0 :C_13_1 :C_15_0"/>
    <junction id=":C_17_0" type="internal" x="5.44" y="0.89" incLanes=":C_7_0 W2C_0 W2C_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_9_0 :C_9_1 :C_11_0 :C_12_0 :C_13_0 :C_13_1"/>
    <junction id=":C_18_0" type="internal" x="0.89" y="-5.44" incLanes=":C_11_0 N2C_0 N2C_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_5_0 :C_5_1 :C_7_0 :C_13_0 :C_13_1 :C_15_0"/>
    <junction id=":C_19_0" type="internal" x="-5.44" y="-0.89" incLanes=":C_15_0 E2C_0 E2C_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_4_0 :C_5_0 :C_5_1 :C_9_0 :C_9_1 :C_11_0"/>
    <junction id=":E_16_0" type="internal" x="199.11" y="5.44" incLanes=":E_3_0 SE2E_0 SE2E_1" intLanes=":E_5_0 :E_5_1 :E_7_0 :E_8_0 :E_9_0 :E_9_1 :E_13_0 :E_13_1 :E_15_0"/>
    <junction id=":E_17_0" type="internal" x="205.44" y="0.89" incLanes=":E_7_0 C2E_0 C2E_1" intLanes=":E_1_0 :E_1_1 :E_3_0 :E_9_0 :E_9_1 :E_11_0 :E_12_0 :E_13_0 :E_13_1"/>
    <junction id=":E_18_0" type="internal" x="200.89" y="-5.44" incLanes=":E_11_0 NE2E_0 NE2E_1" intLanes=":E_0_0 :E_1_0 :E_1_1 :E_5_0 :E_5_1 :E_7_0 :E_13_0 :E_13_1 :E_15_0"/>
    <junction id=":E_19_0" type="internal" x="194.56" y="-0.89" incLanes=":E_15_0 E_e2E_0 E_e2E_1" intLanes=":E_1_0 :E_1_1 :E_3_0 :E_4_0 :E_5_0 :E_5_1 :E_9_0 :E_9_1 :E_11_0"/>
    <junction id=":N_16_0" type="internal" x="-0.89" y="205.44" incLanes=":N_3_0 C2N_0 C2N_1" intLanes=":N_5_0 :N_5_1 :N_7_0 :N_8_0 :N_9_0 :N_9_1 :N_13_0 :N_13_1 :N_15_0"/>
    <junction id=":N_17_0" type="internal" x="5.44" y="200.89" incLanes=":N_7_0 NW2N_0 NW2N_1" intLanes=":N_1_0 :N_1_1 :N_3_0 :N_9_0 :N_9_1 :N_11_0 :N_12_0 :N_13_0 :N_13_1"/>
    <junction id=":N_18_0" type="internal" x="0.89" y="194.56" incLanes=":N_11_0 N_n2N_0 N_n2N_1" intLanes=":N_0_0 :N_1_0 :N_1_1 :N_5_0 :N_5_1 :N_7_0 :N_13_0 :N_13_1 :N_15_0"/>
    <junction id=":N_19_0" type="internal" x="-5.44" y="199.11" incLanes=":N_15_0 NE2N_0 NE2N_1" intLanes=":N_1_0 :N_1_1 :N_3_0 :N_4_0 :N_5_0 :N_5_1 :N_9_0 :N_9_1 :N_11_0"/>
    <junction id=":NE_16_0" type="internal" x="199.11" y="205.44" incLanes=":NE_3_0 E2NE_0 E2NE_1" intLanes=":NE_5_0 :NE_5_1 :NE_7_0 :NE_8_0 :NE_9_0 :NE_9_1 :NE_13_0 :NE_13_1 :NE_15_0"/>
    <junction id=":NE_17_0" type="internal" x="205.44" y="200.89" incLanes=":NE_7_0 N2NE_0 N2NE_1" intLanes=":NE_1_0 :NE_1_1 :NE_3_0 :NE_9_0 :NE_9_1 :NE_11_0 :NE_12_0 :NE_13_0 :NE_13_1"/>
    <junction id=":NE_18_0" type="internal" x="200.89" y="194.56" incLanes=":NE_11_0 NE_n2NE_0 NE_n2NE_1" intLanes=":NE_0_0 :NE_1_0 :NE_1_1 :NE_5_0 :NE_5_1 :NE_7_0 :NE_13_0 :NE_13_1 :NE_15_0"/>
    <junction id=":NE_19_0" type="internal" x="194.56" y="199.11" incLanes=":NE_15_0 NE_e2NE_0 NE_e2NE_1" intLanes=":NE_1_0 :NE_1_1 :NE_3_0 :NE_4_0 :NE_5_0 :NE_5_1 :NE_9_0 :NE_9_1 :NE_11_0"/>
    <junction id=":NW_16_0" type="internal" x="-200.89" y="205.44" incLanes=":NW_3_0 W2NW_0 W2NW_1" intLanes=":NW_5_0 :NW_5_1 :NW_7_0 :NW_8_0 :NW_9_0 :NW_9_1 :NW_13_0 :NW_13_1 :NW_15_0"/>
    <junction id=":NW_17_0" type="internal" x="-194.56" y="200.89" incLanes=":NW_7_0 NW_w2NW_0 NW_w2NW_1" intLanes=":NW_1_0 :NW_1_1 :NW_3_0 :NW_9_0 :NW_9_1 :NW_11_0 :NW_12_0 :NW_13_0 :NW_13_1"/>
    <junction id=":NW_18_0" type="internal" x="-199.11" y="194.56" incLanes=":NW_11_0 NW_n2NW_0 NW_n2NW_1" intLanes=":NW_0_0 :NW_1_0 :NW_1_1 :NW_5_0 :NW_5_1 :NW_7_0 :NW_13_0 :NW_13_1 :NW_15_0"/>
    <junction id=":NW_19_0" type="internal" x="-205.44" y="199.11" incLanes=":NW_15_0 N2NW_0 N2NW_1" intLanes=":NW_1_0 :NW_1_1 :NW_3_0 :NW_4_0 :NW_5_0 :NW_5_1 :NW_9_0 :NW_9_1 :NW_11_0"/>
    <junction id=":S_16_0" type="internal" x="-0.89" y="-194.56" incLanes=":S_3_0 S_s2S_0 S_s2S_1" intLanes=":S_5_0 :S_5_1 :S_7_0 :S_8_0 :S_9_0 :S_9_1 :S_13_0 :S_13_1 :S_15_0"/>
    <junction id=":S_17_0" type="internal" x="5.44" y="-199.11" incLanes=":S_7_0 SW2S_0 SW2S_1" intLanes=":S_1_0 :S_1_1 :S_3_0 :S_9_0 :S_9_1 :S_11_0 :S_12_0 :S_13_0 :S_13_1"/>
    <junction id=":S_18_0" type="internal" x="0.89" y="-205.44" incLanes=":S_11_0 C2S_0 C2S_1" intLanes=":S_0_0 :S_1_0 :S_1_1 :S_5_0 :S_5_1 :S_7_0 :S_13_0 :S_13_1 :S_15_0"/>
    <junction id=":S_19_0" type="internal" x="-5.44" y="-200.89" incLanes=":S_15_0 SE2S_0 SE2S_1" intLanes=":S_1_0 :S_1_1 :S_3_0 :S_4_0 :S_5_0 :S_5_1 :S_9_0 :S_9_1 :S_11_0"/>
    <junction id=":SE_16_0" type="internal" x="199.11" y="-194.56" incLanes=":SE_3_0 SE_s2SE_0 SE_s2SE_1" intLanes=":SE_5_0 :SE_5_1 :SE_7_0 :SE_8_0 :SE_9_0 :SE_9_1 :SE_13_0 :SE_13_1 :SE_15_0"/>
    <junction id=":SE_17_0" type="internal" x="205.44" y="-199.11" incLanes=":SE_7_0 S2SE_0 S2SE_1" intLanes=":SE_1_0 :SE_1_1 :SE_3_0 :SE_9_0 :SE_9_1 :SE_11_0 :SE_12_0 :SE_13_0 :SE_13_1"/>
    <junction id=":SE_18_0" type="internal" x="200.89" y="-205.44" incLanes=":SE_11_0 E2SE_0 E2SE_1" intLanes=":SE_0_0 :SE_1_0 :SE_1_1 :SE_5_0 :SE_5_1 :SE_7_0 :SE_13_0 :SE_13_1 :SE_15_0"/>
    <junction id=":SE_19_0" type="internal" x="194.56" y="-200.89" incLanes=":SE_15_0 SE_e2SE_0 SE_e2SE_1" intLanes=":SE_1_0 :SE_1_1 :SE_3_0 :SE_4_0 :SE_5_0 :SE_5_1 :SE_9_0 :SE_9_1 :SE_11_0"/>
    <junction id=":SW_16_0" type="internal" x="-200.89" y="-194.56" incLanes=":SW_3_0 SW_s2SW_0 SW_s2SW_1" intLanes=":SW_5_0 :SW_5_1 :SW_7_0 :SW_8_0 :SW_9_0 :SW_9_1 :SW_13_0 :SW_13_1 :SW_15_0"/>
    <junction id=":SW_17_0" type="internal" x="-194.56" y="-199.11" incLanes=":SW_7_0 SW_w2SW_0 SW_w2SW_1" intLanes=":SW_1_0 :SW_1_1 :SW_3_0 :SW_9_0 :SW_9_1 :SW_11_0 :SW_12_0 :SW_13_0 :SW_13_1"/>
    <junction id=":SW_18_0" type="internal" x="-199.11" y="-205.44" incLanes=":SW_11_0 W2SW_0 W2SW_1" intLanes=":SW_0_0 :SW_1_0 :SW_1_1 :SW_5_0 :SW_5_1 :SW_7_0 :SW_13_0 :SW_13_1 :SW_15_0"/>
    <junction id=":SW_19_0" type="internal" x="-205.44" y="-200.89" incLanes=":SW_15_0 S2SW_0 S2SW_1" intLanes=":SW_1_0 :SW_1_1 :SW_3_0 :SW_4_0 :SW_5_0 :SW_5_1 :SW_9_0 :SW_9_1 :SW_11_0"/>
    <junction id=":W_16_0" type="internal" x="-200.89" y="5.44" incLanes=":W_3_0 SW2W_0 SW2W_1" intLanes=":W_5_0 :W_5_1 :W_7_0 :W_8_0 :W_9_0 :W_9_1 :W_13_0 :W_13_1 :W_15_0"/>
    <junction id=":W_17_0" type="internal" x="-194.56" y="0.89" incLanes=":W_7_0 W_w2W_0 W_w2W_1" intLanes=":W_1_0 :W_1_1 :W_3_0 :W_9_0 :W_9_1 :W_11_0 :W_12_0 :W_13_0 :W_13_1"/>
    <junction id=":W_18_0" type="internal" x="-199.11" y="-5.44" incLanes=":W_11_0 NW2W_0 NW2W_1" intLanes=":W_0_0 :W_1_0 :W_1_1 :W_5_0 :W_5_1 :W_7_0 :W_13_0 :W_13_1 :W_15_0"/>
    <junction id=":W_19_0" type="internal" x="-205.44" y="-0.89" incLanes=":W_15_0 C2W_0 C2W_1" intLanes=":W_1_0 :W_1_1 :W_3_0 :W_4_0 :W_5_0 :W_5_1 :W_9_0 :W_9_1 :W_11_0"/>

    <connection from="C2E" to="E2SE" fromLane="0" toLane="0" via=":E_12_0" tl="E" linkIndex="12" dir="r" state="o"/>
    <connection from="C2E" to="E2E_e" fromLane="0" toLane="0" via=":E_13_0" tl="E" linkIndex="13" dir="s" state="o"/>
    <connection from="C2E" to="E2E_e" fromLane="1" toLane="1" via=":E_13_1" tl="E" linkIndex="14" dir="s" state="o"/>
    <connection from="C2E" to="E2NE" fromLane="1" toLane="1" via=":E_15_0" tl="E" linkIndex="15" dir="l" state="o"/>
    <connection from="C2N" to="N2NE" fromLane="0" toLane="0" via=":N_8_0" tl="N" linkIndex="8" dir="r" state="O"/>
    <connection from="C2N" to="N2N_n" fromLane="0" toLane="0" via=":N_9_0" tl="N" linkIndex="9" dir="s" state="O"/>
    <connection from="C2N" to="N2N_n" fromLane="1" toLane="1" via=":N_9_1" tl="N" linkIndex="10" dir="s" state="O"/>
    <connection from="C2N" to="N2NW" fromLane="1" toLane="1" via=":N_11_0" tl="N" linkIndex="11" dir="l" state="o"/>
    <connection from="C2S" to="S2SW" fromLane="0" toLane="0" via=":S_0_0" tl="S" linkIndex="0" dir="r" state="O"/>
    <connection from="C2S" to="S2S_s" fromLane="0" toLane="0" via=":S_1_0" tl="S" linkIndex="1" dir="s" state="O"/>
    <connection from="C2S" to="S2S_s" fromLane="1" toLane="1" via=":S_1_1" tl="S" linkIndex="2" dir="s" state="O"/>
    <connection from="C2S" to="S2SE" fromLane="1" toLane="1" via=":S_3_0" tl="S" linkIndex="3" dir="l" state="o"/>
    <connection from="C2W" to="W2NW" fromLane="0" toLane="0" via=":W_4_0" tl="W" linkIndex="4" dir="r" state="o"/>
    <connection from="C2W" to="W2W_w" fromLane="0" toLane="0" via=":W_5_0" tl="W" linkIndex="5" dir="s" state="o"/>
    <connection from="C2W" to="W2W_w" fromLane="1" toLane="1" via=":W_5_1" tl="W" linkIndex="6" dir="s" state="o"/>
    <connection from="C2W" to="W2SW" fromLane="1" toLane="1" via=":W_7_0" tl="W" linkIndex="7" dir="l" state="o"/>
    <connection from="E2C" to="C2N" fromLane="0" toLane="0" via=":C_4_0" tl="C" linkIndex="4" dir="r" state="o"/>
    <connection from="E2C" to="C2W" fromLane="0" toLane="0" via=":C_5_0" tl="C" linkIndex="5" dir="s" state="o"/>
    <connection from="E2C" to="C2W" fromLane="1" toLane="1" via=":C_5_1" tl="C" linkIndex="6" dir="s" state="o"/>
    <connection from="E2C" to="C2S" fromLane="1" toLane="1" via=":C_7_0" tl="C" linkIndex="7" dir="l" state="o"/>
    <connection from="E2NE" to="NE2NE_e" fromLane="0" toLane="0" via=":NE_8_0" tl="NE" linkIndex="8" dir="r" state="O"/>
    <connection from="E2NE" to="NE2NE_n" fromLane="0" toLane="0" via=":NE_9_0" tl="NE" linkIndex="9" dir="s" state="O"/>
    <connection from="E2NE" to="NE2NE_n" fromLane="1" toLane="1" via=":NE_9_1" tl="NE" linkIndex="10" dir="s" state="O"/>
    <connection from="E2NE" to="NE2N" fromLane="1" toLane="1" via=":NE_11_0" tl="NE" linkIndex="11" dir="l" state="o"/>
    <connection from="E2SE" to="SE2S" fromLane="0" toLane="0" via=":SE_0_0" tl="SE" linkIndex="0" dir="r" state="O"/>
    <connection from="E2SE" to="SE2SE_s" fromLane="0" toLane="0" via=":SE_1_0" tl="SE" linkIndex="1" dir="s" state="O"/>
    <connection from="E2SE" to="SE2SE_s" fromLane="1" toLane="1" via=":SE_1_1" tl="SE" linkIndex="2" dir="s" state="O"/>
    <connection from="E2SE" to="SE2SE_e" fromLane="1" toLane="1" via=":SE_3_0" tl="SE" linkIndex="3" dir="l" state="o"/>
    <connection from="E_e2E" to="E2NE" fromLane="0" toLane="0" via=":E_4_0" tl="E" linkIndex="4" dir="r" state="o"/>
    <connection from="E_e2E" to="E2C" fromLane="0" toLane="0" via=":E_5_0" tl="E" linkIndex="5" dir="s" state="o"/>
    <connection from="E_e2E" to="E2C" fromLane="1" toLane="1" via=":E_5_1" tl="E" linkIndex="6" dir="s" state="o"/>
    <connection from="E_e2E" to="E2SE" fromLane="1" toLane="1" via=":E_7_0" tl="E" linkIndex="7" dir="l" state="o"/>
    <connection from="N2C" to="C2W" fromLane="0" toLane="0" via=":C_0_0" tl="C" linkIndex="0" dir="r" state="O"/>
    <connection from="N2C" to="C2S" fromLane="0" toLane="0" via=":C_1_0" tl="C" linkIndex="1" dir="s" state="O"/>
    <connection from="N2C" to="C2S" fromLane="1" toLane="1" via=":C_1_1" tl="C" linkIndex="2" dir="s" state="O"/>
    <connection from="N2C" to="C2E" fromLane="1" toLane="1" via=":C_3_0" tl="C" linkIndex="3" dir="l" state="o"/>
    <connection from="N2NE" to="NE2E" fromLane="0" toLane="0" via=":NE_12_0" tl="NE" linkIndex="12" dir="r" state="o"/>
    <connection from="N2NE" to="NE2NE_e" fromLane="0" toLane="0" via=":NE_13_0" tl="NE" linkIndex="13" dir="s" state="o"/>
    <connection from="N2NE" to="NE2NE_e" fromLane="1" toLane="1" via=":NE_13_1" tl="NE" linkIndex="14" dir="s" state="o"/>
    <connection from="N2NE" to="NE2NE_n" fromLane="1" toLane="1" via=":NE_15_0" tl="NE" linkIndex="15" dir="l" state="o"/>
    <connection from="N2NW" to="NW2NW_n" fromLane="0" toLane="0" via=":NW_4_0" tl="NW" linkIndex="4" dir="r" state="o"/>
    <connection from="N2NW" to="NW2NW_w" fromLane="0" toLane="0" via=":NW_5_0" tl="NW" linkIndex="5" dir="s" state="o"/>
    <connection from="N2NW" to="NW2NW_w" fromLane="1" toLane="1" via=":NW_5_1" tl="NW" linkIndex="6" dir="s" state="o"/>
    <connection from="N2NW" to="NW2W" fromLane="1" toLane="1" via=":NW_7_0" tl="NW" linkIndex="7" dir="l" state="o"/>
    <connection from="NE2E" to="E2C" fromLane="0" toLane="0" via=":E_0_0" tl="E" linkIndex="0" dir="r" state="O"/>
    <connection from="NE2E" to="E2SE" fromLane="0" toLane="0" via=":E_1_0" tl="E" linkIndex="1" dir="s" state="O"/>
    <connection from="NE2E" to="E2SE" fromLane="1" toLane="1" via=":E_1_1" tl="E" linkIndex="2" dir="s" state="O"/>
    <connection from="NE2E" to="E2E_e" fromLane="1" toLane="1" via=":E_3_0" tl="E" linkIndex="3" dir="l" state="o"/>
    <connection from="NE2N" to="N2N_n" fromLane="0" toLane="0" via=":N_4_0" tl="N" linkIndex="4" dir="r" state="o"/>
    <connection from="NE2N" to="N2NW" fromLane="0" toLane="0" via=":N_5_0" tl="N" linkIndex="5" dir="s" state="o"/>
    <connection from="NE2N" to="N2NW" fromLane="1" toLane="1" via=":N_5_1" tl="N" linkIndex="6" dir="s" state="o"/>
    <connection from="NE2N" to="N2C" fromLane="1" toLane="1" via=":N_7_0" tl="N" linkIndex="7" dir="l" state="o"/>
    <connection from="NE_e2NE" to="NE2NE_n" fromLane="0" toLane="0" via=":NE_4_0" tl="NE" linkIndex="4" dir="r" state="o"/>
    <connection from="NE_e2NE" to="NE2N" fromLane="0" toLane="0" via=":NE_5_0" tl="NE" linkIndex="5" dir="s" state="o"/>
    <connection from="NE_e2NE" to="NE2N" fromLane="1" toLane="1" via=":NE_5_1" tl="NE" linkIndex="6" dir="s" state="o"/>
    <connection from="NE_e2NE" to="NE2E" fromLane="1" toLane="1" via=":NE_7_0" tl="NE" linkIndex="7" dir="l" state="o"/>
    <connection from="NE_n2NE" to="NE2N" fromLane="0" toLane="0" via=":NE_0_0" tl="NE" linkIndex="0" dir="r" state="O"/>
    <connection from="NE_n2NE" to="NE2E" fromLane="0" toLane="0" via=":NE_1_0" tl="NE" linkIndex="1" dir="s" state="O"/>
    <connection from="NE_n2NE" to="NE2E" fromLane="1" toLane="1" via=":NE_1_1" tl="NE" linkIndex="2" dir="s" state="O"/>
    <connection from="NE_n2NE" to="NE2NE_e" fromLane="1" toLane="1" via=":NE_3_0" tl="NE" linkIndex="3" dir="l" state="o"/>
    <connection from="NW2N" to="N2C" fromLane="0" toLane="0" via=":N_12_0" tl="N" linkIndex="12" dir="r" state="o"/>
    <connection from="NW2N" to="N2NE" fromLane="0" toLane="0" via=":N_13_0" tl="N" linkIndex="13" dir="s" state="o"/>
    <connection from="NW2N" to="N2NE" fromLane="1" toLane="1" via=":N_13_1" tl="N" linkIndex="14" dir="s" state="o"/>
    <connection from="NW2N" to="N2N_n" fromLane="1" toLane="1" via=":N_15_0" tl="N" linkIndex="15" dir="l" state="o"/>
    <connection from="NW2W" to="W2W_w" fromLane="0" toLane="0" via=":W_0_0" tl="W" linkIndex="0" dir="r" state="O"/>
    <connection from="NW2W" to="W2SW" fromLane="0" toLane="0" via=":W_1_0" tl="W" linkIndex="1" dir="s" state="O"/>
    <connection from="NW2W" to="W2SW" fromLane="1" toLane="1" via=":W_1_1" tl="W" linkIndex="2" dir="s" state="O"/>
    <connection from="NW2W" to="W2C" fromLane="1" toLane="1" via=":W_3_0" tl="W" linkIndex="3" dir="l" state="o"/>
    <connection from="NW_n2NW" to="NW2NW_w" fromLane="0" toLane="0" via=":NW_0_0" tl="NW" linkIndex="0" dir="r" state="O"/>
    <connection from="NW_n2NW" to="NW2W" fromLane="0" toLane="0" via=":NW_1_0" tl="NW" linkIndex="1" dir="s" state="O"/>
    <connection from="NW_n2NW" to="NW2W" fromLane="1" toLane="1" via=":NW_1_1" tl="NW" linkIndex="2" dir="s" state="O"/>
    <connection from="NW_n2NW" to="NW2N" fromLane="1" toLane="1" via=":NW_3_0" tl="NW" linkIndex="3" dir="l" state="o"/>
    <connection from="NW_w2NW" to="NW2W" fromLane="0" toLane="0" via=":NW_12_0" tl="NW" linkIndex="12" dir="r" state="o"/>
    <connection from="NW_w2NW" to="NW2N" fromLane="0" toLane="0" via=":NW_13_0" tl="NW" linkIndex="13" dir="s" state="o"/>
    <connection from="NW_w2NW" to="NW2N" fromLane="1" toLane="1" via=":NW_13_1" tl="NW" linkIndex="14" dir="s" state="o"/>
    <connection from="NW_w2NW" to="NW2NW_n" fromLane="1" toLane="1" via=":NW_15_0" tl="NW" linkIndex="15" dir="l" state="o"/>
    <connection from="N_n2N" to="N2NW" fromLane="0" toLane="0" via=":N_0_0" tl="N" linkIndex="0" dir="r" state="O"/>
    <connection from="N_n2N" to="N2C" fromLane="0" toLane="0" via=":N_1_0" tl="N" linkIndex="1" dir="s" state="O"/>
    <connection from="N_n2N" to="N2C" fromLane="1" toLane="1" via=":N_1_1" tl="N" linkIndex="2" dir="s" state="O"/>
    <connection from="N_n2N" to="N2NE" fromLane="1" toLane="1" via=":N_3_0" tl="N" linkIndex="3" dir="l" state="o"/>
    <connection from="S2C" to="C2E" fromLane="0" toLane="0" via=":C_8_0" tl="C" linkIndex="8" dir="r" state="O"/>
    <connection from="S2C" to="C2N" fromLane="0" toLane="0" via=":C_9_0" tl="C" linkIndex="9" dir="s" state="O"/>
    <connection from="S2C" to="C2N" fromLane="1" toLane="1" via=":C_9_1" tl="C" linkIndex="10" dir="s" state="O"/>
    <connection from="S2C" to="C2W" fromLane="1" toLane="1" via=":C_11_0" tl="C" linkIndex="11" dir="l" state="o"/>
    <connection from="S2SE" to="SE2SE_s" fromLane="0" toLane="0" via=":SE_12_0" tl="SE" linkIndex="12" dir="r" state="o"/>
    <connection from="S2SE" to="SE2SE_e" fromLane="0" toLane="0" via=":SE_13_0" tl="SE" linkIndex="13" dir="s" state="o"/>
    <connection from="S2SE" to="SE2SE_e" fromLane="1" toLane="1" via=":SE_13_1" tl="SE" linkIndex="14" dir="s" state="o"/>
    <connection from="S2SE" to="SE2E" fromLane="1" toLane="1" via=":SE_15_0" tl="SE" linkIndex="15" dir="l" state="o"/>
    <connection from="S2SW" to="SW2W" fromLane="0" toLane="0" via=":SW_4_0" tl="SW" linkIndex="4" dir="r" state="o"/>
    <connection from="S2SW" to="SW2SW_w" fromLane="0" toLane="0" via=":SW_5_0" tl="SW" linkIndex="5" dir="s" state="o"/>
    <connection from="S2SW" to="SW2SW_w" fromLane="1" toLane="1" via=":SW_5_1" tl="SW" linkIndex="6" dir="s" state="o"/>
    <connection from="S2SW" to="SW2SW_s" fromLane="1" toLane="1" via=":SW_7_0" tl="SW" linkIndex="7" dir="l" state="o"/>
    <connection from="SE2E" to="E2E_e" fromLane="0" toLane="0" via=":E_8_0" tl="E" linkIndex="8" dir="r" state="O"/>
    <connection from="SE2E" to="E2NE" fromLane="0" toLane="0" via=":E_9_0" tl="E" linkIndex="9" dir="s" state="O"/>
    <connection from="SE2E" to="E2NE" fromLane="1" toLane="1" via=":E_9_1" tl="E" linkIndex="10" dir="s" state="O"/>
    <connection from="SE2E" to="E2C" fromLane="1" toLane="1" via=":E_11_0" tl="E" linkIndex="11" dir="l" state="o"/>
    <connection from="SE2S" to="S2C" fromLane="0" toLane="0" via=":S_4_0" tl="S" linkIndex="4" dir="r" state="o"/>
    <connection from="SE2S" to="S2SW" fromLane="0" toLane="0" via=":S_5_0" tl="S" linkIndex="5" dir="s" state="o"/>
    <connection from="SE2S" to="S2SW" fromLane="1" toLane="1" via=":S_5_1" tl="S" linkIndex="6" dir="s" state="o"/>
    <connection from="SE2S" to="S2S_s" fromLane="1" toLane="1" via=":S_7_0" tl="S" linkIndex="7" dir="l" state="o"/>
    <connection from="SE_e2SE" to="SE2E" fromLane="0" toLane="0" via=":SE_4_0" tl="SE" linkIndex="4" dir="r" state="o"/>
    <connection from="SE_e2SE" to="SE2S" fromLane="0" toLane="0" via=":SE_5_0" tl="SE" linkIndex="5" dir="s" state="o"/>
    <connection from="SE_e2SE" to="SE2S" fromLane="1" toLane="1" via=":SE_5_1" tl="SE" linkIndex="6" dir="s" state="o"/>
    <connection from="SE_e2SE" to="SE2SE_s" fromLane="1" toLane="1" via=":SE_7_0" tl="SE" linkIndex="7" dir="l" state="o"/>
    <connection from="SE_s2SE" to="SE2SE_e" fromLane="0" toLane="0" via=":SE_8_0" tl="SE" linkIndex="8" dir="r" state="O"/>
    <connection from="SE_s2SE" to="SE2E" fromLane="0" toLane="0" via=":SE_9_0" tl="SE" linkIndex="9" dir="s" state="O"/>
    <connection from="SE_s2SE" to="SE2E" fromLane="1" toLane="1" via=":SE_9_1" tl="SE" linkIndex="10" dir="s" state="O"/>
    <connection from="SE_s2SE" to="SE2S" fromLane="1" toLane="1" via=":SE_11_0" tl="SE" linkIndex="11" dir="l" state="o"/>
    <connection from="SW2S" to="S2S_s" fromLane="0" toLane="0" via=":S_12_0" tl="S" linkIndex="12" dir="r" state="o"/>
    <connection from="SW2S" to="S2SE" fromLane="0" toLane="0" via=":S_13_0" tl="S" linkIndex="13" dir="s" state="o"/>
    <connection from="SW2S" to="S2SE" fromLane="1" toLane="1" via=":S_13_1" tl="S" linkIndex="14" dir="s" state="o"/>
    <connection from="SW2S" to="S2C" fromLane="1" toLane="1" via=":S_15_0" tl="S" linkIndex="15" dir="l" state="o"/>
    <connection from="SW2W" to="W2C" fromLane="0" toLane="0" via=":W_8_0" tl="W" linkIndex="8" dir="r" state="O"/>
    <connection from="SW2W" to="W2NW" fromLane="0" toLane="0" via=":W_9_0" tl="W" linkIndex="9" dir="s" state="O"/>
    <connection from="SW2W" to="W2NW" fromLane="1" toLane="1" via=":W_9_1" tl="W" linkIndex="10" dir="s" state="O"/>
    <connection from="SW2W" to="W2W_w" fromLane="1" toLane="1" via=":W_11_0" tl="W" linkIndex="11" dir="l" state="o"/>
    <connection from="SW_s2SW" to="SW2S" fromLane="0" toLane="0" via=":SW_8_0" tl="SW" linkIndex="8" dir="r" state="O"/>
    <connection from="SW_s2SW" to="SW2W" fromLane="0" toLane="0" via=":SW_9_0" tl="SW" linkIndex="9" dir="s" state="O"/>
    <connection from="SW_s2SW" to="SW2W" fromLane="1" toLane="1" via=":SW_9_1" tl="SW" linkIndex="10" dir="s" state="O"/>
    <connection from="SW_s2SW" to="SW2SW_w" fromLane="1" toLane="1" via=":SW_11_0" tl="SW" linkIndex="11" dir="l" state="o"/>
    <connection from="SW_w2SW" to="SW2SW_s" fromLane="0" toLane="0" via=":SW_12_0" tl="SW" linkIndex="12" dir="r" state="o"/>
    <connection from="SW_w2SW" to="SW2S" fromLane="0" toLane="0" via=":SW_13_0" tl="SW" linkIndex="13" dir="s" state="o"/>
    <connection from="SW_w2SW" to="SW2S" fromLane="1" toLane="1" via=":SW_13_1" tl="SW" linkIndex="14" dir="s" state="o"/>
    <connection from="SW_w2SW" to="SW2W" fromLane="1" toLane="1" via=":SW_15_0" tl="SW" linkIndex="15" dir="l" state="o"/>
    <connection from="S_s2S" to="S2SE" fromLane="0" toLane="0" via=":S_8_0" tl="S" linkIndex="8" dir="r" state="O"/>
    <connection from="S_s2S" to="S2C" fromLane="0" toLane="0" via=":S_9_0" tl="S" linkIndex="9" dir="s" state="O"/>
    <connection from="S_s2S" to="S2C" fromLane="1" toLane="1" via=":S_9_1" tl="S" linkIndex="10" dir="s" state="O"/>
    <connection from="S_s2S" to="S2SW" fromLane="1" toLane="1" via=":S_11_0" tl="S" linkIndex="11" dir="l" state="o"/>
    <connection from="W2C" to="C2S" fromLane="0" toLane="0" via=":C_12_0" tl="C" linkIndex="12" dir="r" state="o"/>
    <connection from="W2C" to="C2E" fromLane="0" toLane="0" via=":C_13_0" tl="C" linkIndex="13" dir="s" state="o"/>
    <connection from="W2C" to="C2E" fromLane="1" toLane="1" via=":C_13_1" tl="C" linkIndex="14" dir="s" state="o"/>
    <connection from="W2C" to="C2N" fromLane="1" toLane="1" via=":C_15_0" tl="C" linkIndex="15" dir="l" state="o"/>
    <connection from="W2NW" to="NW2N" fromLane="0" toLane="0" via=":NW_8_0" tl="NW" linkIndex="8" dir="r" state="O"/>
    <connection from="W2NW" to="NW2NW_n" fromLane="0" toLane="0" via=":NW_9_0" tl="NW" linkIndex="9" dir="s" state="O"/>
    <connection from="W2NW" to="NW2NW_n" fromLane="1" toLane="1" via=":NW_9_1" tl="NW" linkIndex="10" dir="s" state="O"/>
    <connection from="W2NW" to="NW2NW_w" fromLane="1" toLane="1" via=":NW_11_0" tl="NW" linkIndex="11" dir="l" state="o"/>
    <connection from="W2SW" to="SW2SW_w" fromLane="0" toLane="0" via=":SW_0_0" tl="SW" linkIndex="0" dir="r" state="O"/>
    <connection from="W2SW" to="SW2SW_s" fromLane="0" toLane="0" via=":SW_1_0" tl="SW" linkIndex="1" dir="s" state="O"/>
    <connection from="W2SW" to="SW2SW_s" fromLane="1" toLane="1" via=":SW_1_1" tl="SW" linkIndex="2" dir="s" state="O"/>
    <connection from="W2SW" to="SW2S" fromLane="1" toLane="1" via=":SW_3_0" tl="SW" linkIndex="3" dir="l" state="o"/>
    <connection from="W_w2W" to="W2SW" fromLane="0" toLane="0" via=":W_12_0" tl="W" linkIndex="12" dir="r" state="o"/>
    <connection from="W_w2W" to="W2C" fromLane="0" toLane="0" via=":W_13_0" tl="W" linkIndex="13" dir="s" state="o"/>
    <connection from="W_w2W" to="W2C" fromLane="1" toLane="1" via=":W_13_1" tl="W" linkIndex="14" dir="s" state="o"/>
    <connection from="W_w2W" to="W2NW" fromLane="1" toLane="1" via=":W_15_0" tl="W" linkIndex="15" dir="l" state="o"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_3" to="C2E" fromLane="0" toLane="1" via=":C_16_0" dir="l" state="m"/>
    <connection from=":C_16" to="C2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_4" to="C2N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_5" to="C2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="C2W" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_7" to="C2S" fromLane="0" toLane="1" via=":C_17_0" dir="l" state="m"/>
    <connection from=":C_17" to="C2S" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_8" to="C2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_9" to="C2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="C2N" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_11" to="C2W" fromLane="0" toLane="1" via=":C_18_0" dir="l" state="m"/>
    <connection from=":C_18" to="C2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_12" to="C2S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_13" to="C2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_13" to="C2E" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_15" to="C2N" fromLane="0" toLane="1" via=":C_19_0" dir="l" state="m"/>
    <connection from=":C_19" to="C2N" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":E_0" to="E2C" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":E_1" to="E2SE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":E_1" to="E2SE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":E_3" to="E2E_e" fromLane="0" toLane="1" via=":E_16_0" dir="l" state="m"/>
    <connection from=":E_16" to="E2E_e" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":E_4" to="E2NE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":E_5" to="E2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":E_5" to="E2C" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":E_7" to="E2SE" fromLane="0" toLane="1" via=":E_17_0" dir="l" state="m"/>
    <connection from=":E_17" to="E2SE" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":E_8" to="E2E_e" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":E_9" to="E2NE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":E_9" to="E2NE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":E_11" to="E2C" fromLane="0" toLane="1" via=":E_18_0" dir="l" state="m"/>
    <connection from=":E_18" to="E2C" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":E_12" to="E2SE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":E_13" to="E2E_e" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":E_13" to="E2E_e" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":E_15" to="E2NE" fromLane="0" toLane="1" via=":E_19_0" dir="l" state="m"/>
    <connection from=":E_19" to="E2NE" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":N_0" to="N2NW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":N_1" to="N2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":N_1" to="N2C" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":N_3" to="N2NE" fromLane="0" toLane="1" via=":N_16_0" dir="l" state="m"/>
    <connection from=":N_16" to="N2NE" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":N_4" to="N2N_n" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":N_5" to="N2NW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":N_5" to="N2NW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":N_7" to="N2C" fromLane="0" toLane="1" via=":N_17_0" dir="l" state="m"/>
    <connection from=":N_17" to="N2C" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":N_8" to="N2NE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":N_9" to="N2N_n" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":N_9" to="N2N_n" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":N_11" to="N2NW" fromLane="0" toLane="1" via=":N_18_0" dir="l" state="m"/>
    <connection from=":N_18" to="N2NW" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":N_12" to="N2C" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":N_13" to="N2NE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":N_13" to="N2NE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":N_15" to="N2N_n" fromLane="0" toLane="1" via=":N_19_0" dir="l" state="m"/>
    <connection from=":N_19" to="N2N_n" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NE_0" to="NE2N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NE_1" to="NE2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NE_1" to="NE2E" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NE_3" to="NE2NE_e" fromLane="0" toLane="1" via=":NE_16_0" dir="l" state="m"/>
    <connection from=":NE_16" to="NE2NE_e" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NE_4" to="NE2NE_n" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NE_5" to="NE2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NE_5" to="NE2N" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NE_7" to="NE2E" fromLane="0" toLane="1" via=":NE_17_0" dir="l" state="m"/>
    <connection from=":NE_17" to="NE2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NE_8" to="NE2NE_e" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NE_9" to="NE2NE_n" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NE_9" to="NE2NE_n" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NE_11" to="NE2N" fromLane="0" toLane="1" via=":NE_18_0" dir="l" state="m"/>
    <connection from=":NE_18" to="NE2N" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NE_12" to="NE2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NE_13" to="NE2NE_e" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NE_13" to="NE2NE_e" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NE_15" to="NE2NE_n" fromLane="0" toLane="1" via=":NE_19_0" dir="l" state="m"/>
    <connection from=":NE_19" to="NE2NE_n" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NW_0" to="NW2NW_w" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NW_1" to="NW2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NW_1" to="NW2W" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NW_3" to="NW2N" fromLane="0" toLane="1" via=":NW_16_0" dir="l" state="m"/>
    <connection from=":NW_16" to="NW2N" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NW_4" to="NW2NW_n" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NW_5" to="NW2NW_w" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NW_5" to="NW2NW_w" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NW_7" to="NW2W" fromLane="0" toLane="1" via=":NW_17_0" dir="l" state="m"/>
    <connection from=":NW_17" to="NW2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NW_8" to="NW2N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NW_9" to="NW2NW_n" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NW_9" to="NW2NW_n" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NW_11" to="NW2NW_w" fromLane="0" toLane="1" via=":NW_18_0" dir="l" state="m"/>
    <connection from=":NW_18" to="NW2NW_w" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":NW_12" to="NW2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":NW_13" to="NW2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":NW_13" to="NW2N" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":NW_15" to="NW2NW_n" fromLane="0" toLane="1" via=":NW_19_0" dir="l" state="m"/>
    <connection from=":NW_19" to="NW2NW_n" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":S_0" to="S2SW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":S_1" to="S2S_s" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":S_1" to="S2S_s" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":S_3" to="S2SE" fromLane="0" toLane="1" via=":S_16_0" dir="l" state="m"/>
    <connection from=":S_16" to="S2SE" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":S_4" to="S2C" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":S_5" to="S2SW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":S_5" to="S2SW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":S_7" to="S2S_s" fromLane="0" toLane="1" via=":S_17_0" dir="l" state="m"/>
    <connection from=":S_17" to="S2S_s" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":S_8" to="S2SE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":S_9" to="S2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":S_9" to="S2C" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":S_11" to="S2SW" fromLane="0" toLane="1" via=":S_18_0" dir="l" state="m"/>
    <connection from=":S_18" to="S2SW" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":S_12" to="S2S_s" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":S_13" to="S2SE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":S_13" to="S2SE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":S_15" to="S2C" fromLane="0" toLane="1" via=":S_19_0" dir="l" state="m"/>
    <connection from=":S_19" to="S2C" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SE_0" to="SE2S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SE_1" to="SE2SE_s" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SE_1" to="SE2SE_s" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SE_3" to="SE2SE_e" fromLane="0" toLane="1" via=":SE_16_0" dir="l" state="m"/>
    <connection from=":SE_16" to="SE2SE_e" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SE_4" to="SE2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SE_5" to="SE2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SE_5" to="SE2S" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SE_7" to="SE2SE_s" fromLane="0" toLane="1" via=":SE_17_0" dir="l" state="m"/>
    <connection from=":SE_17" to="SE2SE_s" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SE_8" to="SE2SE_e" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SE_9" to="SE2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SE_9" to="SE2E" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SE_11" to="SE2S" fromLane="0" toLane="1" via=":SE_18_0" dir="l" state="m"/>
    <connection from=":SE_18" to="SE2S" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SE_12" to="SE2SE_s" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SE_13" to="SE2SE_e" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SE_13" to="SE2SE_e" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SE_15" to="SE2E" fromLane="0" toLane="1" via=":SE_19_0" dir="l" state="m"/>
    <connection from=":SE_19" to="SE2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SW_0" to="SW2SW_w" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SW_1" to="SW2SW_s" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SW_1" to="SW2SW_s" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SW_3" to="SW2S" fromLane="0" toLane="1" via=":SW_16_0" dir="l" state="m"/>
    <connection from=":SW_16" to="SW2S" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SW_4" to="SW2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SW_5" to="SW2SW_w" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SW_5" to="SW2SW_w" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SW_7" to="SW2SW_s" fromLane="0" toLane="1" via=":SW_17_0" dir="l" state="m"/>
    <connection from=":SW_17" to="SW2SW_s" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SW_8" to="SW2S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SW_9" to="SW2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SW_9" to="SW2W" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SW_11" to="SW2SW_w" fromLane="0" toLane="1" via=":SW_18_0" dir="l" state="m"/>
    <connection from=":SW_18" to="SW2SW_w" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":SW_12" to="SW2SW_s" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":SW_13" to="SW2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":SW_13" to="SW2S" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":SW_15" to="SW2W" fromLane="0" toLane="1" via=":SW_19_0" dir="l" state="m"/>
    <connection from=":SW_19" to="SW2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":W_0" to="W2W_w" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":W_1" to="W2SW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_1" to="W2SW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":W_3" to="W2C" fromLane="0" toLane="1" via=":W_16_0" dir="l" state="m"/>
    <connection from=":W_16" to="W2C" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":W_4" to="W2NW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":W_5" to="W2W_w" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_5" to="W2W_w" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":W_7" to="W2SW" fromLane="0" toLane="1" via=":W_17_0" dir="l" state="m"/>
    <connection from=":W_17" to="W2SW" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":W_8" to="W2C" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":W_9" to="W2NW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_9" to="W2NW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":W_11" to="W2W_w" fromLane="0" toLane="1" via=":W_18_0" dir="l" state="m"/>
    <connection from=":W_18" to="W2W_w" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":W_12" to="W2SW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":W_13" to="W2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_13" to="W2C" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":W_15" to="W2NW" fromLane="0" toLane="1" via=":W_19_0" dir="l" state="m"/>
    <connection from=":W_19" to="W2NW" fromLane="0" toLane="1" dir="l" state="M"/>

</net>
