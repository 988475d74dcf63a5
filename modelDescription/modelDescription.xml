<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SecureCaev" guid="{b1f27a04-f401-25e8-4486-629c200131b5}" description="Ego follower of a CACC platoon with a single-particle-model battery behind a BMS power loop, under acceleration (Delta_a) and current-sensor (Delta_I) attacks and attacks on the communicated speed, the voltage sensor, the controller&apos;s parameters and the V2V link (jammed, delayed, replayed), with motion, battery, link and controller residuals and a defender adding u_RL" version="0.1.0" license="Apache-2.0" generationTool="caev-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SecureCaev" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="m2/s">
      <BaseUnit m="2" s="-1"/>
    </Unit>
    <Unit name="mol/m3">
      <BaseUnit m="-3" mol="1"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="C">
      <BaseUnit s="1" A="1"/>
      <DisplayUnit name="A.h" factor="0.0002777777777777778"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" factor="1.0" offset="-273.15"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="A/W">
      <BaseUnit kg="-1" m="-2" s="3" A="1"/>
    </Unit>
    <Unit name="W.s2/m">
      <BaseUnit kg="1" m="1" s="-1"/>
    </Unit>
    <Unit name="1/(V.s)">
      <BaseUnit kg="-1" m="-2" s="2" A="1"/>
    </Unit>
    <Unit name="A.m2.5/mol1.5"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="PowerLoop" description="Power loop">
      <Enumeration>
        <Item name="ideal" value="0" description="The BMS drives the sensed power to the request (K_b -&gt; infinity)."/>
        <Item name="literal" value="1" description="Paper Eq. 10 with the literal K_b (u = 0.29 u_cmd: the attack-free follower collides)."/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="LeaderProfile" description="Leader profile">
      <Enumeration>
        <Item name="us06" value="0" description="EPA US06 Supplemental FTP (600 s), the paper&apos;s profile."/>
        <Item name="udds" value="1" description="EPA Urban Dynamometer Driving Schedule (1369 s)."/>
        <Item name="hwfet" value="2" description="EPA Highway Fuel Economy Test (765 s)."/>
        <Item name="constant" value="3" description="Constant speed leader.initial_speed."/>
        <Item name="external" value="4" description="w_c and a_c supplied by the caller every step (platoon chaining)."/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="DefenderMode" description="Defender mode">
      <Enumeration>
        <Item name="off" value="0" description="u_RL = 0 (no defender)."/>
        <Item name="baseline" value="1" description="Model-based baseline: cancels the net disturbance estimated from the motion residual."/>
        <Item name="oracle" value="2" description="Oracle bound: knows the attack exactly (what no defender can beat)."/>
        <Item name="ppo" value="3" description="The recommended embedded PPO policy (incremental, odd in the residuals, on the baseline)."/>
        <Item name="external" value="4" description="u_RL from the u_rl input (an external agent), sampled at the agent sample times."/>
        <Item name="ppo_paper" value="5" description="The paper-faithful embedded PPO policy (memoryless on [e, r_v])."/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="WindowPolicy" description="Voltage-window policy">
      <Enumeration>
        <Item name="error" value="0" description="Stop the run with a voltage-window error."/>
        <Item name="warn" value="1" description="Keep going (the model counts the internal steps where V left the window)."/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Fallback" description="Link fallback">
      <Enumeration>
        <Item name="hold" value="0" description="Hold the last data received (speed and acceleration) until packets arrive again."/>
        <Item name="acc" value="1" description="ACC from the ego&apos;s own sensors while packets are lost: radar gap and closing speed, no a_c feed-forward."/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Life-cycle events: instantiation, initialization, reset, FMU states"/>
    <Category name="logStatusWarning" description="Calls that return a Warning status"/>
    <Category name="logStatusDiscard" description="Calls that return Discard (FMI 2.0: a step the model could not take)"/>
    <Category name="logStatusError" description="Calls that return Error"/>
    <Category name="logStatusFatal" description="Calls that return Fatal"/>
    <Category name="logAll" description="Everything, including a trace of every call"/>
    <Category name="logBmsLimit" description="Warnings when the BMS current window engages (the current saturates at its edge; the step still succeeds)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="600.0" stepSize="0.01"/>
  <VendorAnnotations>
    <Tool name="SecureCaev">
      <EnumerationVariables>
        <Variable name="bms.mode" declaredType="PowerLoop"/>
        <Variable name="leader.profile" declaredType="LeaderProfile"/>
        <Variable name="defender.mode" declaredType="DefenderMode"/>
        <Variable name="solver.voltage_window" declaredType="WindowPolicy"/>
        <Variable name="link.fallback" declaredType="Fallback"/>
      </EnumerationVariables>
    </Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="cacc.h" valueReference="1" description="Time headway h" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.6" min="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="cacc.kp" valueReference="2" description="CACC proportional gain k_p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s2" start="0.7" min="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="cacc.kd" valueReference="3" description="CACC derivative gain k_d" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="1.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="cacc.dr" valueReference="4" description="Standstill distance d_r (unsafe region d &lt; d_r)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="5.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="vehicle.tau" valueReference="5" description="Powertrain lag tau (the paper uses tau = h)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.6" min="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="vehicle.brake_hold" valueReference="6" description="Brakes at standstill: 0 = linear (the paper&apos;s model, brakes through zero into reverse), 1 = hold (w &gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="battery.anode.radius" valueReference="7" description="Anode particle radius R_p,n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2e-6" min="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="battery.anode.diffusivity" valueReference="8" description="Anode solid diffusivity D_n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2/s" start="3.9e-14" min="0.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="battery.anode.c_max" valueReference="9" description="Anode maximum concentration c_max,n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="mol/m3" start="30555.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="battery.anode.thickness" valueReference="10" description="Anode thickness L_n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="8.8e-5" min="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="battery.anode.active_fraction" valueReference="11" description="Anode active volume fraction eps_s,n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.49" min="0.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="battery.anode.c_init" valueReference="12" description="Anode initial concentration (must be &lt; c_max,n)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="mol/m3" start="22610.7" min="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="battery.anode.m_ref" valueReference="13" description="Anode exchange-current constant m_ref,n [(A/m2)(m3/mol)^1.5]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A.m2.5/mol1.5" start="4.854e-6" min="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="battery.cathode.radius" valueReference="14" description="Cathode particle radius R_p,p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2e-6" min="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="battery.cathode.diffusivity" valueReference="15" description="Cathode solid diffusivity D_p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2/s" start="1e-14" min="0.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="battery.cathode.c_max" valueReference="16" description="Cathode maximum concentration c_max,p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="mol/m3" start="51555.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="battery.cathode.thickness" valueReference="17" description="Cathode thickness L_p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="8e-5" min="0.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="battery.cathode.active_fraction" valueReference="18" description="Cathode active volume fraction eps_s,p" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.59" min="0.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="battery.cathode.c_init" valueReference="19" description="Cathode initial concentration (must be &lt; c_max,p)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="mol/m3" start="25777.5" min="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="battery.cathode.m_ref" valueReference="20" description="Cathode exchange-current constant m_ref,p [(A/m2)(m3/mol)^1.5]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A.m2.5/mol1.5" start="2.252e-6" min="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="battery.area" valueReference="21" description="Electrode plate area A" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2" start="0.060459444" min="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="battery.c_electrolyte" valueReference="22" description="Electrolyte concentration c_e" causality="parameter" variability="fixed" initial="exact">
      <Real unit="mol/m3" start="1000.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="battery.temperature" valueReference="23" description="Cell temperature T (isothermal)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="K" displayUnit="degC" start="298.15" min="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="battery.contact_resistance" valueReference="24" description="Contact (film) resistance R_f" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Ohm" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="battery.v_min" valueReference="25" description="Lower end of the voltage window" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="2.8" min="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="battery.v_max" valueReference="26" description="Upper end of the voltage window (must be &gt; v_min)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="4.2" min="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="battery.shells" valueReference="27" description="Radial resolution M: finite-volume shells per particle" causality="parameter" variability="fixed" initial="exact">
      <Integer start="20" min="3" max="64"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="bms.mode" valueReference="28" description="Power-loop mode (0=ideal, 1=literal). ideal: The BMS drives the sensed power to the request (K_b -&gt; infinity). literal: Paper Eq. 10 with the literal K_b (u = 0.29 u_cmd: the attack-free follower collides)." causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="bms.kappa" valueReference="29" description="u/P converter gain kappa" causality="parameter" variability="fixed" initial="exact">
      <Real unit="W.s2/m" start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="bms.kb" valueReference="30" description="BMS proportional gain K_b (literal power loop)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A/W" start="0.1" min="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="bms.current_limit" valueReference="31" description="BMS current window [-I_ch, I_dis] and [v_min, v_max]: 0 = off (an infeasible request or V outside the window fails the step), 1 = on (the current saturates at the window&apos;s edge)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="bms.i_discharge_max" valueReference="32" description="BMS discharge current limit I_dis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" start="30.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="bms.i_charge_max" valueReference="33" description="BMS charge (regeneration) current limit I_ch: I &gt;= -I_ch" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" start="15.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="leader.profile" valueReference="34" description="Leader speed source (0=us06, 1=udds, 2=hwfet, 3=constant, 4=external). us06: EPA US06 Supplemental FTP (600 s), the paper&apos;s profile. udds: EPA Urban Dynamometer Driving Schedule (1369 s). hwfet: EPA Highway Fuel Economy Test (765 s). constant: Constant speed leader.initial_speed. external: w_c and a_c supplied by the caller every step (platoon chaining)." causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="4"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="leader.time_offset" valueReference="35" description="Where in the drive cycle the run starts" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="leader.initial_speed" valueReference="36" description="Speed added to the cycle (the constant leader&apos;s speed)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="residual.lambda" valueReference="37" description="Motion-estimator pole lambda (0 selects 1/tau)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="residual.observer_gain" valueReference="38" description="Battery-observer voltage-injection gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/(V.s)" start="0.05" min="0.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="defender.mode" valueReference="39" description="Defender (0=off, 1=baseline, 2=oracle, 3=ppo, 4=external, 5=ppo_paper). off: u_RL = 0 (no defender). baseline: Model-based baseline: cancels the net disturbance estimated from the motion residual. oracle: Oracle bound: knows the attack exactly (what no defender can beat). ppo: The recommended embedded PPO policy (incremental, odd in the residuals, on the baseline). external: u_RL from the u_rl input (an external agent), sampled at the agent sample times. ppo_paper: The paper-faithful embedded PPO policy (memoryless on [e, r_v])." causality="parameter" variability="tunable" initial="exact">
      <Integer start="0" min="0" max="5"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="defender.sample_time" valueReference="40" description="Agent sample time T_s" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.1" min="1e-6"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="defender.a_min" valueReference="41" description="Lower action bound a_min of u_RL" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s2" start="-10.0" max="0.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="defender.a_max" valueReference="42" description="Upper action bound a_max of u_RL" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s2" start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="noise.seed" valueReference="43" description="Seed of the measurement-noise generator (xoshiro256**)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="noise.gap.sigma" valueReference="44" description="Measurement noise: standard deviation on the gap d" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="noise.gap.bias" valueReference="45" description="Measurement noise: constant bias on the gap d" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="noise.speed.sigma" valueReference="46" description="Measurement noise: standard deviation on the ego speed w" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="noise.speed.bias" valueReference="47" description="Measurement noise: constant bias on the ego speed w" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="noise.accel.sigma" valueReference="48" description="Measurement noise: standard deviation on the ego acceleration a" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="noise.accel.bias" valueReference="49" description="Measurement noise: constant bias on the ego acceleration a" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="noise.pred_speed.sigma" valueReference="50" description="Measurement noise: standard deviation on the received predecessor speed w_c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="noise.pred_speed.bias" valueReference="51" description="Measurement noise: constant bias on the received predecessor speed w_c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0.0"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="noise.pred_accel.sigma" valueReference="52" description="Measurement noise: standard deviation on the received predecessor acceleration a_c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="noise.pred_accel.bias" valueReference="53" description="Measurement noise: constant bias on the received predecessor acceleration a_c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="noise.voltage.sigma" valueReference="54" description="Measurement noise: standard deviation on the terminal voltage V" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="noise.voltage.bias" valueReference="55" description="Measurement noise: constant bias on the terminal voltage V" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="noise.current.sigma" valueReference="56" description="Measurement noise: standard deviation on the current sensor (observer input)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="noise.current.bias" valueReference="57" description="Measurement noise: constant bias on the current sensor (observer input)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" start="0.0"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="solver.internal_step" valueReference="58" description="Internal RK4 step (independent of the communication step)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.01" min="1e-6" max="1.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="solver.voltage_window" valueReference="59" description="When V leaves [v_min, v_max] (0=error, 1=warn). error: Stop the run with a voltage-window error. warn: Keep going (the model counts the internal steps where V left the window)." causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="link.packet_period" valueReference="60" description="Period of the V2V packet slots (where jamming can lose a packet)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.1" min="0.001" max="60.0"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="link.fallback" valueReference="61" description="What the controller does while packets are lost (0=hold, 1=acc). hold: Hold the last data received (speed and acceleration) until packets arrive again. acc: ACC from the ego&apos;s own sensors while packets are lost: radar gap and closing speed, no a_c feed-forward." causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="link.seed" valueReference="62" description="Seed of the packet-loss generator (xoshiro256**)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="link.max_delay" valueReference="63" description="Largest allowed link delay attack.delay (for the external leader its inputs are kept for the last 256 communication steps)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="2.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="link.coordinated" valueReference="64" description="Speed attack on the link: 0 = independent (w_c + Delta_w), 1 = coordinated (w_c + Delta_w + the integral of Delta_a: a consistent speed/acceleration pair)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="defender.threshold" valueReference="65" description="Detector threshold theta on |r_v|: at an agent sample with |r_v| &lt;= theta the baseline and the incremental policy hold u_RL (u_k = u_k-1) and the memoryless policy gives 0; the oracle and the external agent always act. 0 = off (act at every sample). Pick it from the false-alarm table of the noise level" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s2" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="nominal.tau" valueReference="66" description="Defender&apos;s model: powertrain lag tau the motion estimator and the baseline assume (default = the plant&apos;s default; set vehicle.tau alone for a mismatched plant)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.6" min="0.0"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="nominal.kappa" valueReference="67" description="Defender&apos;s model: u/P gain kappa the oracle converts the current attack with (default = the plant&apos;s default bms.kappa)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="W.s2/m" start="10.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="nominal.anode_active_fraction" valueReference="68" description="Defender&apos;s model: anode active volume fraction of the battery observer&apos;s cell (capacity; default = the plant&apos;s default; lower the plant&apos;s for an aged cell)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.49" min="0.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="nominal.cathode_active_fraction" valueReference="69" description="Defender&apos;s model: cathode active volume fraction of the battery observer&apos;s cell (default = the plant&apos;s default)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.59" min="0.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="nominal.contact_resistance" valueReference="70" description="Defender&apos;s model: film resistance of the battery observer&apos;s cell (default = the plant&apos;s default; raise the plant&apos;s for an aged cell)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Ohm" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="nominal.temperature" valueReference="71" description="Defender&apos;s model: temperature of the battery observer&apos;s cell (default = the plant&apos;s default)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="K" displayUnit="degC" start="298.15" min="0.0"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="attack.delta_a" valueReference="100" description="Acceleration attack Delta_a, added to the communicated a_c" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="attack.delta_i" valueReference="101" description="Current-sensor attack Delta_I, added to the sensed battery current" causality="input" variability="continuous">
      <Real unit="A" start="0.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="leader.w_c" valueReference="102" description="Predecessor speed w_c (used when leader.profile = 4, external)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0.0"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="leader.a_c" valueReference="103" description="Predecessor acceleration a_c (used when leader.profile = 4, external)" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="defender.u_rl" valueReference="104" description="Defender action u_RL from an external agent (used when defender.mode = 4, sampled every T_s)" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="attack.delta_w" valueReference="105" description="Speed attack Delta_w, added to the communicated w_c (with link.coordinated = 1 the attacker also adds its integrated Delta_a)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0.0"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="attack.delta_v" valueReference="106" description="Voltage-sensor attack Delta_V, added to the sensed terminal voltage (the BMS power loop and the battery observer read it)" causality="input" variability="continuous">
      <Real unit="V" start="0.0" min="-1.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="attack.delta_kp" valueReference="107" description="Tampering of the controller&apos;s proportional gain: it uses k_p*(1 + value); 0 = untampered (the motion estimator keeps the nominal k_p)" causality="input" variability="continuous">
      <Real unit="1" start="0.0" min="-1.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="attack.delta_kd" valueReference="108" description="Tampering of the controller&apos;s derivative gain: it uses k_d*(1 + value); 0 = untampered (the motion estimator keeps the nominal k_d)" causality="input" variability="continuous">
      <Real unit="1" start="0.0" min="-1.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="attack.delta_h" valueReference="109" description="Tampering of the controller&apos;s time headway: it uses h*(1 + value); 0 = untampered (the motion estimator keeps the nominal h)" causality="input" variability="continuous">
      <Real unit="1" start="0.0" min="-1.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="attack.loss" valueReference="110" description="Jamming of the link: probability that a packet (every link.packet_period) is lost; 1 = every packet, 0 = the ideal link" causality="input" variability="continuous">
      <Real unit="1" start="0.0" min="0.0" max="1.0"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="attack.delay" valueReference="111" description="Delay of the link: the controller receives the predecessor&apos;s data of t - delay (at most link.max_delay; a replay of a recorded window is a delay)" causality="input" variability="continuous">
      <Real unit="s" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="d" valueReference="1000" description="Gap to the predecessor d" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="w" valueReference="1001" description="Ego speed w" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable name="a" valueReference="1002" description="Ego acceleration a (the powertrain/brake actuator&apos;s, first-order lag of u)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable name="a_real" valueReference="1003" description="Realised acceleration dw/dt (0 while the brakes hold the car at standstill)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 88 -->
    <ScalarVariable name="e" valueReference="1004" description="Spacing error e = d - h*w - d_r" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 89 -->
    <ScalarVariable name="e_dot" valueReference="1005" description="Spacing-error rate de/dt = w_c - w - h*a" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 90 -->
    <ScalarVariable name="w_c" valueReference="1006" description="Predecessor speed w_c" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 91 -->
    <ScalarVariable name="a_c" valueReference="1007" description="Predecessor acceleration a_c (true, before the attack)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 92 -->
    <ScalarVariable name="delta_a" valueReference="1008" description="Acceleration attack Delta_a on the communicated a_c" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 93 -->
    <ScalarVariable name="delta_i" valueReference="1009" description="Current-sensor attack Delta_I" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 94 -->
    <ScalarVariable name="u_req" valueReference="1010" description="CACC request u_req&apos; = kp*e + kd*de/dt + a_c + Delta_a" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 95 -->
    <ScalarVariable name="u_rl" valueReference="1011" description="Defender action u_RL (zero-order hold)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 96 -->
    <ScalarVariable name="u_cmd" valueReference="1012" description="Command to the u/P converter u_cmd = u_req&apos; + u_RL" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 97 -->
    <ScalarVariable name="p_req" valueReference="1013" description="Power request P_req = kappa*u_cmd" causality="output" variability="continuous" initial="calculated">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- index 98 -->
    <ScalarVariable name="current" valueReference="1014" description="Battery current I (&gt; 0 discharge)" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 99 -->
    <ScalarVariable name="current_sensed" valueReference="1015" description="Sensed current I + Delta_I" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 100 -->
    <ScalarVariable name="voltage" valueReference="1016" description="Terminal voltage V" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 101 -->
    <ScalarVariable name="ocv" valueReference="1017" description="Open-circuit voltage at the surface stoichiometries" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 102 -->
    <ScalarVariable name="power" valueReference="1018" description="Delivered power P = V*I" causality="output" variability="continuous" initial="calculated">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- index 103 -->
    <ScalarVariable name="u" valueReference="1019" description="Powertrain input u = P/kappa" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 104 -->
    <ScalarVariable name="bms_limit" valueReference="1020" description="BMS current window active: 0 none, +1 discharge side (I_dis or V = v_min), -1 charge side (-I_ch or V = v_max)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 105 -->
    <ScalarVariable name="cs_anode" valueReference="1021" description="Anode surface concentration c_a (the paper&apos;s anode concentration)" causality="output" variability="continuous" initial="calculated">
      <Real unit="mol/m3"/>
    </ScalarVariable>
    <!-- index 106 -->
    <ScalarVariable name="cs_cathode" valueReference="1022" description="Cathode surface concentration" causality="output" variability="continuous" initial="calculated">
      <Real unit="mol/m3"/>
    </ScalarVariable>
    <!-- index 107 -->
    <ScalarVariable name="soc" valueReference="1023" description="State of charge (anode mean stoichiometry on its 0-100 % window)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 108 -->
    <ScalarVariable name="r_v_d" valueReference="1024" description="Motion residual, gap component d_m - d_hat (measured gap)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 109 -->
    <ScalarVariable name="r_v_w" valueReference="1025" description="Motion residual, speed component w_m - w_hat (measured speed)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 110 -->
    <ScalarVariable name="r_v" valueReference="1026" description="Motion residual r_v = a_m - a_hat (measured acceleration; the agent&apos;s observation)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 111 -->
    <ScalarVariable name="r_b" valueReference="1027" description="Battery residual r_b = V_m - V_hat (measured voltage, with the attack Delta_V)" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 112 -->
    <ScalarVariable name="v_hat" valueReference="1028" description="Battery observer&apos;s voltage V_hat" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 113 -->
    <ScalarVariable name="charge" valueReference="1029" description="Charge delivered since the start, integral of I dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="C" displayUnit="A.h"/>
    </ScalarVariable>
    <!-- index 114 -->
    <ScalarVariable name="unsafe_gap" valueReference="1030" description="1 while d &lt; d_r" causality="output" variability="discrete" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 115 -->
    <ScalarVariable name="collision" valueReference="1031" description="1 once d &lt;= 0 has occurred" causality="output" variability="discrete" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 116 -->
    <ScalarVariable name="min_margin" valueReference="1032" description="Running min(d - d_r)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 117 -->
    <ScalarVariable name="delta_w" valueReference="1033" description="Speed attack Delta_w on the communicated w_c" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 118 -->
    <ScalarVariable name="delta_v" valueReference="1034" description="Voltage-sensor attack Delta_V" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 119 -->
    <ScalarVariable name="w_c_rx" valueReference="1035" description="Predecessor speed as received (delayed or held by the link, with Delta_w and the coordinated attacker&apos;s integrated Delta_a)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 120 -->
    <ScalarVariable name="a_c_rx" valueReference="1036" description="Predecessor acceleration as received (delayed or held by the link, with Delta_a)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 121 -->
    <ScalarVariable name="link_lost" valueReference="1037" description="1 while the receiver misses the packets of the link" causality="output" variability="discrete" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 122 -->
    <ScalarVariable name="r_link_w" valueReference="1038" description="Link residual, speed: received w_c - locally predicted w_c" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- index 123 -->
    <ScalarVariable name="r_link_a" valueReference="1039" description="Link residual, acceleration: received a_c - locally predicted a_c" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 124 -->
    <ScalarVariable name="r_u" valueReference="1040" description="Controller residual: the issued request u_req&apos; - the nominal CACC law (untampered k_p, k_d, h) on the measured signals and the received data" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="84" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies="74"/>
      <Unknown index="90" dependencies="74"/>
      <Unknown index="91" dependencies="75"/>
      <Unknown index="92" dependencies="72"/>
      <Unknown index="93" dependencies="73"/>
      <Unknown index="94" dependencies="72 74 75 77 79 80 81 83"/>
      <Unknown index="95" dependencies=""/>
      <Unknown index="96" dependencies="72 74 75 77 79 80 81 83"/>
      <Unknown index="97" dependencies="72 74 75 77 79 80 81 83"/>
      <Unknown index="98" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="99" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="100" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="101" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="102" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="103" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="104" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="105" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="106" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="107" dependencies=""/>
      <Unknown index="108" dependencies=""/>
      <Unknown index="109" dependencies=""/>
      <Unknown index="110" dependencies=""/>
      <Unknown index="111" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="112" dependencies="72 73 74 75 77 78 79 80 81 83"/>
      <Unknown index="113" dependencies=""/>
      <Unknown index="114" dependencies=""/>
      <Unknown index="115" dependencies=""/>
      <Unknown index="116" dependencies=""/>
      <Unknown index="117" dependencies="77"/>
      <Unknown index="118" dependencies="78"/>
      <Unknown index="119" dependencies="74 77 83"/>
      <Unknown index="120" dependencies="72 75 83"/>
      <Unknown index="121" dependencies=""/>
      <Unknown index="122" dependencies="77 83"/>
      <Unknown index="123" dependencies="72 83"/>
      <Unknown index="124" dependencies="79 80 81"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="84" dependencies="1 4 34 35 36 74"/>
      <Unknown index="85" dependencies="34 35 36 74"/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies=""/>
      <Unknown index="90" dependencies="34 35 36 74"/>
      <Unknown index="91" dependencies="34 35 75"/>
      <Unknown index="92" dependencies="72"/>
      <Unknown index="93" dependencies="73"/>
      <Unknown index="94" dependencies="34 35 72 75 77 81 83"/>
      <Unknown index="95" dependencies=""/>
      <Unknown index="96" dependencies="34 35 72 75 77 81 83"/>
      <Unknown index="97" dependencies="29 34 35 72 75 77 81 83"/>
      <Unknown index="98" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="99" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="100" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="101" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="102" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="103" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="104" dependencies=""/>
      <Unknown index="105" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="106" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 72 73 75 77 78 81 83"/>
      <Unknown index="107" dependencies="9 10 11 12 16 17 18 19 25 26"/>
      <Unknown index="108" dependencies="45"/>
      <Unknown index="109" dependencies="47"/>
      <Unknown index="110" dependencies="49"/>
      <Unknown index="111" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 55 57 68 69 70 71 72 73 75 77 78 81 83"/>
      <Unknown index="112" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 57 68 69 70 71 72 73 75 77 78 81 83"/>
      <Unknown index="113" dependencies=""/>
      <Unknown index="114" dependencies="34 74"/>
      <Unknown index="115" dependencies=""/>
      <Unknown index="116" dependencies="1 34 35 36 74"/>
      <Unknown index="117" dependencies="77"/>
      <Unknown index="118" dependencies="78"/>
      <Unknown index="119" dependencies="34 35 36 74 77"/>
      <Unknown index="120" dependencies="34 35 72 75 83"/>
      <Unknown index="121" dependencies=""/>
      <Unknown index="122" dependencies="51 77"/>
      <Unknown index="123" dependencies="53 72 83"/>
      <Unknown index="124" dependencies="45 47 49 81"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
