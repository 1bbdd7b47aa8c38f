<?xml version="1.0" encoding="UTF-8" standalone="yes"?>
<ndm>
    <oem id="CCSDS_OEM_VERS" version="2.0">
        <header>
            <CREATION_DATE>2025-057T18:18:07.830Z</CREATION_DATE>
            <ORIGINATOR>JSC</ORIGINATOR>
        </header>
        <body>
            <segment>
                <metadata>
                    <OBJECT_NAME>ISS</OBJECT_NAME>
                    <OBJECT_ID>1998-067-A</OBJECT_ID>
                    <CENTER_NAME>EARTH</CENTER_NAME>
                    <REF_FRAME>EME2000</REF_FRAME>
                    <TIME_SYSTEM>UTC</TIME_SYSTEM>
                    <START_TIME>2025-057T12:00:00.000Z</START_TIME>
                    <STOP_TIME>2025-072T12:00:00.000Z</STOP_TIME>
                </metadata>
                <data>
                    <COMMENT>Units are in kg and m^2</COMMENT>
                    <COMMENT>MASS=454339.00</COMMENT>
                    <COMMENT>DRAG_AREA=1791.90</COMMENT>
                    <COMMENT>DRAG_COEFF=1.95</COMMENT>
                    <COMMENT>SOLAR_RAD_AREA=0.00</COMMENT>
                    <COMMENT>SOLAR_RAD_COEFF=0.00</COMMENT>
                    <COMMENT>Orbits start at the ascending node epoch </COMMENT>
                    <COMMENT>ISS first asc. node: EPOCH = 2025-02-26T13:00:51.921 $ ORBIT = 1800 $ LAN(DEG) = 143.20256</COMMENT>
                    <COMMENT>ISS last asc. node : EPOCH = 2025-03-13T10:30:18.047 $ ORBIT = 2031 $ LAN(DEG) = 92.38517</COMMENT>
                    <COMMENT>Begin sequence of events</COMMENT>
                    <COMMENT>TRAJECTORY EVENT SUMMARY:</COMMENT>
                    <COMMENT></COMMENT>
                    <COMMENT>|       EVENT        |       TIG        | ORB |   DV    |   HA    |   HP    |</COMMENT>
                    <COMMENT>|                    |       GMT        |     |   M/S   |   KM    |   KM    |</COMMENT>
                    <COMMENT>|                    |                  |     |  (F/S)  |  (NM)   |  (NM)   |</COMMENT>
                    <COMMENT>=============================================================================</COMMENT>
                    <COMMENT> 91P Launch            058:21:24:27.000             0.0     422.7     412.9</COMMENT>
                    <COMMENT>                                                   (0.0)   (228.2)   (223.0)</COMMENT>
                    <COMMENT></COMMENT>
                    <COMMENT> 91P Dock              060:23:03:50.000             0.0     422.9     412.1</COMMENT>
                    <COMMENT>                                                   (0.0)   (228.4)   (222.5)</COMMENT>
                    <COMMENT></COMMENT>
                    <COMMENT> Crew10 Launch         071:23:48:54.000             0.0     424.3     408.4</COMMENT>
                    <COMMENT>                                                   (0.0)   (229.1)   (220.5)</COMMENT>
                    <COMMENT></COMMENT>
                    <COMMENT> Crew10 Dock           072:11:54:54.000             0.0     424.6     408.1</COMMENT>
                    <COMMENT>                                                   (0.0)   (229.3)   (220.3)</COMMENT>
                    <COMMENT></COMMENT>
                    <COMMENT>=============================================================================</COMMENT>
                    <COMMENT>End sequence of events</COMMENT>
                    <stateVector>
                        <EPOCH>2025-057T12:00:00.000Z</EPOCH>
                        <X units="km">236.607189722756</X>
                        <Y units="km">-5167.4525798095301</Y>
                        <Z units="km">4405.8223442860099</Z>
                        <X_DOT units="km/s">6.3567712722254601</X_DOT>
                        <Y_DOT units="km/s">-2.60482660992353</Y_DOT>
                        <Z_DOT units="km/s">-3.3862048965773899</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:04:00.000Z</EPOCH>
                        <X units="km">1735.1270094085601</X>
                        <Y units="km">-5597.3535428241203</Y>
                        <Z units="km">3442.5630659068402</Z>
                        <X_DOT units="km/s">6.054727659478</X_DOT>
                        <Y_DOT units="km/s">-0.95570969696164998</Y_DOT>
                        <Z_DOT units="km/s">-4.5919578443920503</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:08:00.000Z</EPOCH>
                        <X units="km">3107.5793745853998</X>
                        <Y units="km">-5620.5647801946498</Y>
                        <Z units="km">2228.4782502100802</Z>
                        <X_DOT units="km/s">5.31255548325157</X_DOT>
                        <Y_DOT units="km/s">0.76356765935201998</Y_DOT>
                        <Z_DOT units="km/s">-5.4635731098841802</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:12:00.000Z</EPOCH>
                        <X units="km">4254.1703552240597</X>
                        <Y units="km">-5235.2592670174399</Y>
                        <Z units="km">851.96959367903696</Z>
                        <X_DOT units="km/s">4.1840488528899202</X_DOT>
                        <Y_DOT units="km/s">2.4277441186495401</Y_DOT>
                        <Z_DOT units="km/s">-5.9371498839938903</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:16:00.000Z</EPOCH>
                        <X units="km">5091.5432377902598</X>
                        <Y units="km">-4469.41233085761</Y>
                        <Z units="km">-586.64491787329598</Z>
                        <X_DOT units="km/s">2.7515615632990298</X_DOT>
                        <Y_DOT units="km/s">3.9152942921593699</Y_DOT>
                        <Z_DOT units="km/s">-5.9779466889292401</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:20:00.000Z</EPOCH>
                        <X units="km">5558.9507871777196</X>
                        <Y units="km">-3378.7897164117799</Y>
                        <Z units="km">-1982.51878406176</Z>
                        <X_DOT units="km/s">1.1199411893862099</X_DOT>
                        <Y_DOT units="km/s">5.1176631018525001</Y_DOT>
                        <Z_DOT units="km/s">-5.5832479634958503</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:24:00.000Z</EPOCH>
                        <X units="km">5622.7064789455799</X>
                        <Y units="km">-2042.8047033310299</Y>
                        <Z units="km">-3234.0405216691902</Z>
                        <X_DOT units="km/s">-0.59160962916964999</X_DOT>
                        <Y_DOT units="km/s">5.9475808307438696</Y_DOT>
                        <Z_DOT units="km/s">-4.7825011813342604</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:28:00.000Z</EPOCH>
                        <X units="km">5278.5526705523898</X>
                        <Y units="km">-558.60144477440201</Y>
                        <Z units="km">-4250.2916395485599</Z>
                        <X_DOT units="km/s">-2.25861569520342</X_DOT>
                        <Y_DOT units="km/s">6.3454304650282403</Y_DOT>
                        <Z_DOT units="km/s">-3.63474486285125</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:32:00.000Z</EPOCH>
                        <X units="km">4551.8058668549602</X>
                        <Y units="km">966.10690890035301</Y>
                        <Z units="km">-4957.6168105721499</Z>
                        <X_DOT units="km/s">-3.7606037817723599</X_DOT>
                        <Y_DOT units="km/s">6.2832031921239304</Y_DOT>
                        <Z_DOT units="km/s">-2.2238402248080602</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:36:00.000Z</EPOCH>
                        <X units="km">3495.3570140134202</X>
                        <Y units="km">2420.8479058476801</Y>
                        <Z units="km">-5304.8333413369201</Z>
                        <X_DOT units="km/s">-4.98957577737304</X_DOT>
                        <Y_DOT units="km/s">5.7659543255363204</Y_DOT>
                        <Z_DOT units="km/s">-0.65203844656552001</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:40:00.000Z</EPOCH>
                        <X units="km">2185.7816440387601</X>
                        <Y units="km">3700.2703108316</Y>
                        <Z units="km">-5266.7851732824001</Z>
                        <X_DOT units="km/s">-5.8572591912838199</X_DOT>
                        <Y_DOT units="km/s">4.8310137681814904</Y_DOT>
                        <Z_DOT units="km/s">0.96728050822851996</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:44:00.000Z</EPOCH>
                        <X units="km">717.86962920442397</X>
                        <Y units="km">4711.6036478284695</Y>
                        <Z units="km">inf</Z>
                        <X_DOT units="km/s">-6.3009858633987701</X_DOT>
                        <Y_DOT units="km/s">3.5452868358333398</Y_DOT>
                        <Z_DOT units="km/s">2.51737853541055</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:48:00.000Z</EPOCH>
                        <X units="km">-802.06855233302304</X>
                        <Y units="km">5381.2606956065401</Y>
                        <Z units="km">-4072.9914881121499</Z>
                        <X_DOT units="km/s">-6.28801964888752</X_DOT>
                        <Y_DOT units="km/s">2.0008636624565801</Y_DOT>
                        <Z_DOT units="km/s">3.8860427530621302</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:52:00.000Z</EPOCH>
                        <X units="km">-2263.7421428666498</X>
                        <Y units="km">5660.1864918189003</Y>
                        <Z units="km">-3003.3381055515501</Z>
                        <X_DOT units="km/s">-5.8181901755243999</X_DOT>
                        <Y_DOT units="km/s">0.30893084294982998</Y_DOT>
                        <Z_DOT units="km/s">4.97348423947754</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T12:56:00.000Z</EPOCH>
                        <X units="km">-3560.7993235420599</X>
                        <Y units="km">5527.5560033351603</Y>
                        <Z units="km">-1714.69848502232</Z>
                        <X_DOT units="km/s">-4.9244122825385297</X_DOT>
                        <Y_DOT units="km/s">-1.4078007372414101</Y_DOT>
                        <Z_DOT units="km/s">5.6995567074000997</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:00:00.000Z</EPOCH>
                        <X units="km">-4598.6188369821502</X>
                        <Y units="km">4992.5187470786996</Y>
                        <Z units="km">-300.87869690481199</Z>
                        <X_DOT units="km/s">-3.67103342206679</X_DOT>
                        <Y_DOT units="km/s">-3.02379726935995</Y_DOT>
                        <Z_DOT units="km/s">6.01006591173189</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:04:00.000Z</EPOCH>
                        <X units="km">-5301.3907646073303</X>
                        <Y units="km">4093.74307157774</Y>
                        <Z units="km">1134.9181919710099</Z>
                        <X_DOT units="km/s">-2.1495293583556401</X_DOT>
                        <Y_DOT units="km/s">-4.4202203263213597</Y_DOT>
                        <Z_DOT units="km/s">5.8814989939997</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:08:00.000Z</EPOCH>
                        <X units="km">-5617.8474734535002</X>
                        <Y units="km">2896.6564018313002</Y>
                        <Z units="km">2487.77625531374</Z>
                        <X_DOT units="km/s">-0.47159102186673002</X_DOT>
                        <Y_DOT units="km/s">-5.49441277942182</Y_DOT>
                        <Z_DOT units="km/s">5.3232005754280696</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:12:00.000Z</EPOCH>
                        <X units="km">-5525.08615411352</X>
                        <Y units="km">1488.5648179299001</Y>
                        <Z units="km">3658.9079790295</Z>
                        <X_DOT units="km/s">1.2396429273080001</X_DOT>
                        <Y_DOT units="km/s">-6.1678676171484703</Y_DOT>
                        <Z_DOT units="km/s">4.3765341710803503</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:16:00.000Z</EPOCH>
                        <X units="km">-5030.1764047855904</X>
                        <Y units="km">-27.886653856660399</Y>
                        <Z units="km">4562.9757144089399</Z>
                        <X_DOT units="km/s">2.8591587531630198</X_DOT>
                        <Y_DOT units="km/s">-6.3920155696018002</Y_DOT>
                        <Z_DOT units="km/s">3.11142667240104</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:20:00.000Z</EPOCH>
                        <X units="km">-4169.4749893148601</X>
                        <Y units="km">-1542.32680111641</Y>
                        <Z units="km">5134.2994355302098</Z>
                        <X_DOT units="km/s">4.2693891880732604</X_DOT>
                        <Y_DOT units="km/s">-6.1513448288374599</Y_DOT>
                        <Z_DOT units="km/s">1.6206834319141501</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:24:00.000Z</EPOCH>
                        <X units="km">-3005.8202795362699</X>
                        <Y units="km">-2944.7137472781701</Y>
                        <Z units="km">5331.5233099890002</Z>
                        <X_DOT units="km/s">5.3685018518244201</X_DOT>
                        <Y_DOT units="km/s">-5.4640208178347702</Y_DOT>
                        <Z_DOT units="km/s">0.01295103435656</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:28:00.000Z</EPOCH>
                        <X units="km">-1623.88551934103</X>
                        <Y units="km">-4133.2625961694903</Y>
                        <Z units="km">5140.4855829493399</Z>
                        <X_DOT units="km/s">6.0774088495623699</X_DOT>
                        <Y_DOT units="km/s">-4.3802150104314803</Y_DOT>
                        <Z_DOT units="km/s">-1.5951665323139701</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:32:00.000Z</EPOCH>
                        <X units="km">-124.05159808035</X>
                        <Y units="km">-5021.7081467886601</Y>
                        <Z units="km">4575.1521002965901</Z>
                        <X_DOT units="km/s">6.3450336907819702</X_DOT>
                        <Y_DOT units="km/s">nan</Y_DOT>
                        <Z_DOT units="km/s">-3.0871967228608299</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:36:00.000Z</EPOCH>
                        <X units="km">1384.7799371861399</X>
                        <Y units="km">-5545.4726318072499</Y>
                        <Z units="km">3676.6254871341998</Z>
                        <X_DOT units="km/s">6.1518834189676097</X_DOT>
                        <Y_DOT units="km/s">-1.3596570678178099</Y_DOT>
                        <Z_DOT units="km/s">-4.3548269425595096</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:40:00.000Z</EPOCH>
                        <X units="km">2792.99768420696</X>
                        <Y units="km">-5666.3675439295102</Y>
                        <Z units="km">2510.2423673498301</Z>
                        <X_DOT units="km/s">5.5116465066607798</X_DOT>
                        <Y_DOT units="km/s">0.3584546148526</Y_DOT>
                        <Z_DOT units="km/s">-5.3056367667189699</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:44:00.000Z</EPOCH>
                        <X units="km">3998.2295140391102</X>
                        <Y units="km">-5375.4643104356001</Y>
                        <Z units="km">1160.910695665</Z>
                        <X_DOT units="km/s">4.4706466706378203</X_DOT>
                        <Y_DOT units="km/s">2.0509908480082801</Y_DOT>
                        <Z_DOT units="km/s">-5.8700077592353797</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:48:00.000Z</EPOCH>
                        <X units="km">4912.8524525561097</X>
                        <Y units="km">-4693.8501417995503</Y>
                        <Z units="km">-273.04846862951001</Z>
                        <X_DOT units="km/s">3.10476283639444</X_DOT>
                        <Y_DOT units="km/s">3.5944145931551601</Y_DOT>
                        <Z_DOT units="km/s">-6.0065292085833697</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:52:00.000Z</EPOCH>
                        <X units="km">5470.4761793914004</X>
                        <Y units="km">-3671.1405815048201</Y>
                        <Z units="km">-1687.12281394823</Z>
                        <X_DOT units="km/s">1.51393158772383</X_DOT>
                        <Y_DOT units="km/s">4.8760549225404102</Y_DOT>
                        <Z_DOT units="km/s">-5.7053844632373503</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T13:56:00.000Z</EPOCH>
                        <X units="km">5630.82808124862</X>
                        <Y units="km">-2381.8122374704199</Y>
                        <Z units="km">-2978.3434885377201</Z>
                        <X_DOT units="km/s">-0.18554539864517</X_DOT>
                        <Y_DOT units="km/s">5.8027331213547502</Y_DOT>
                        <Z_DOT units="km/s">-4.9891434633088698</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:00:00.000Z</EPOCH>
                        <X units="km">5382.6255455890996</X>
                        <Y units="km">-919.64790639882199</Y>
                        <Z units="km">-4052.8690402923598</Z>
                        <X_DOT units="km/s">-1.8699454795010499</X_DOT>
                        <Y_DOT units="km/s">6.3077096212172403</Y_DOT>
                        <Z_DOT units="km/s">-3.9107411005745001</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:04:00.000Z</EPOCH>
                        <X units="km">4744.2407360665902</X>
                        <Y units="km">609.19865352723002</Y>
                        <Z units="km">-4832.7872892894702</Z>
                        <X_DOT units="km/s">-3.4173702586140098</X_DOT>
                        <Y_DOT units="km/s">6.3551784854903799</Y_DOT>
                        <Z_DOT units="km/s">-2.5491076094002301</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:08:00.000Z</EPOCH>
                        <X units="km">3762.2036872404801</X>
                        <Y units="km">2093.92900328209</Y>
                        <Z units="km">-5261.6554026592403</Z>
                        <X_DOT units="km/s">-4.7164567830714601</X_DOT>
                        <Y_DOT units="km/s">5.9423822262927199</Y_DOT>
                        <Z_DOT units="km/s">-1.0030824594691601</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:12:00.000Z</EPOCH>
                        <X units="km">2507.73351030394</X>
                        <Y units="km">3427.0331011051098</Y>
                        <Z units="km">-5308.4264186415403</Z>
                        <X_DOT units="km/s">-5.67395692515292</X_DOT>
                        <Y_DOT units="km/s">5.0992443414799604</Y_DOT>
                        <Z_DOT units="km/s">0.61577893479302004</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:16:00.000Z</EPOCH>
                        <X units="km">1071.6310395830501</X>
                        <Y units="km">4511.8954000724798</Y>
                        <Z units="km">-4969.5946829627601</Z>
                        <X_DOT units="km/s">-6.2208481036924201</X_DOT>
                        <Y_DOT units="km/s">3.88610996996516</Y_DOT>
                        <Z_DOT units="km/s">2.1908190065227102</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:20:00.000Z</EPOCH>
                        <X units="km">-442.13369832161499</X>
                        <Y units="km">5269.6527534864299</Y>
                        <Z units="km">-4269.4766233545797</Z>
                        <X_DOT units="km/s">-6.3170632328793097</X_DOT>
                        <Y_DOT units="km/s">2.3897633140463399</Y_DOT>
                        <Z_DOT units="km/s">3.6081728413701701</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:24:00.000Z</EPOCH>
                        <X units="km">-1923.7716873956299</X>
                        <Y units="km">5644.8949967092503</Y>
                        <Z units="km">-3258.5925182290198</Z>
                        <X_DOT units="km/s">-5.9545506677365703</X_DOT>
                        <Y_DOT units="km/s">0.71778864879762005</Y_DOT>
                        <Z_DOT units="km/s">4.7646278917086304</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:28:00.000Z</EPOCH>
                        <X units="km">-3265.5461423572101</X>
                        <Y units="km">5609.8154118883604</Y>
                        <Z units="km">-2010.1949502074899</Z>
                        <X_DOT units="km/s">-5.1584607492500396</X_DOT>
                        <Y_DOT units="km/s">-1.00871788110522</Y_DOT>
                        <Z_DOT units="km/s">5.5751687885883197</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:32:00.000Z</EPOCH>
                        <X units="km">-4369.6340190383698</X>
                        <Y units="km">5166.4383341355197</Y>
                        <Z units="km">-615.08385748845205</Z>
                        <X_DOT units="km/s">-3.9858363211717101</X_DOT>
                        <Y_DOT units="km/s">-2.6637738936470199</Y_DOT>
                        <Z_DOT units="km/s">5.9795505162387004</Z_DOT>
                    </stateVector>
                    <stateVector>
                        <EPOCH>2025-057T14:36:00.000Z</EPOCH>
                        <X units="km">-5155.3890153721204</X>
                        <Y units="km">4346.68139390329</Y>
                        <Z units="km">824.962781516679</Z>
                        <X_DOT units="km/s">-2.5219787619634499</X_DOT>
                        <Y_DOT units="km/s">-4.1258285297398798</Y_DOT>
                        <Z_DOT units="km/s">5.9472081986486902</Z_DOT>
                    </stateVector>
</data>
            </segment>
        </body>
    </oem>
</ndm>
