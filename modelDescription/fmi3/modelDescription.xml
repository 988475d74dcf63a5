<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SecureCaev" instantiationToken="{b1f27a04-f401-25e8-4486-629c200131b5}" description="Ego follower of a CACC platoon with a single-particle-model battery behind a BMS power loop, under acceleration (Delta_a) and current-sensor (Delta_I) attacks and attacks on the communicated speed, the voltage sensor, the controller&apos;s parameters and the V2V link (jammed, delayed, replayed), with motion, battery, link and controller residuals and a defender adding u_RL" version="0.1.0" license="Apache-2.0" generationTool="caev-fmu 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="SecureCaev" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <EnumerationType name="PowerLoop" description="Power loop">
      <Item name="ideal" value="0" description="The BMS drives the sensed power to the request (K_b -&gt; infinity)."/>
      <Item name="literal" value="1" description="Paper Eq. 10 with the literal K_b (u = 0.29 u_cmd: the attack-free follower collides)."/>
    </EnumerationType>
    <EnumerationType name="LeaderProfile" description="Leader profile">
      <Item name="us06" value="0" description="EPA US06 Supplemental FTP (600 s), the paper&apos;s profile."/>
      <Item name="udds" value="1" description="EPA Urban Dynamometer Driving Schedule (1369 s)."/>
      <Item name="hwfet" value="2" description="EPA Highway Fuel Economy Test (765 s)."/>
      <Item name="constant" value="3" description="Constant speed leader.initial_speed."/>
      <Item name="external" value="4" description="w_c and a_c supplied by the caller every step (platoon chaining)."/>
    </EnumerationType>
    <EnumerationType name="DefenderMode" description="Defender mode">
      <Item name="off" value="0" description="u_RL = 0 (no defender)."/>
      <Item name="baseline" value="1" description="Model-based baseline: cancels the net disturbance estimated from the motion residual."/>
      <Item name="oracle" value="2" description="Oracle bound: knows the attack exactly (what no defender can beat)."/>
      <Item name="ppo" value="3" description="The recommended embedded PPO policy (incremental, odd in the residuals, on the baseline)."/>
      <Item name="external" value="4" description="u_RL from the u_rl input (an external agent), sampled at the agent sample times."/>
      <Item name="ppo_paper" value="5" description="The paper-faithful embedded PPO policy (memoryless on [e, r_v])."/>
    </EnumerationType>
    <EnumerationType name="WindowPolicy" description="Voltage-window policy">
      <Item name="error" value="0" description="Stop the run with a voltage-window error."/>
      <Item name="warn" value="1" description="Keep going (the model counts the internal steps where V left the window)."/>
    </EnumerationType>
    <EnumerationType name="Fallback" description="Link fallback">
      <Item name="hold" value="0" description="Hold the last data received (speed and acceleration) until packets arrive again."/>
      <Item name="acc" value="1" description="ACC from the ego&apos;s own sensors while packets are lost: radar gap and closing speed, no a_c feed-forward."/>
    </EnumerationType>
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
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="cacc.h" valueReference="1" description="Time headway h" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.6" min="0.0"/>
    <Float64 name="cacc.kp" valueReference="2" description="CACC proportional gain k_p" causality="parameter" variability="fixed" initial="exact" unit="1/s2" start="0.7" min="0.0"/>
    <Float64 name="cacc.kd" valueReference="3" description="CACC derivative gain k_d" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="1.0" min="0.0"/>
    <Float64 name="cacc.dr" valueReference="4" description="Standstill distance d_r (unsafe region d &lt; d_r)" causality="parameter" variability="fixed" initial="exact" unit="m" start="5.0" min="0.0"/>
    <Float64 name="vehicle.tau" valueReference="5" description="Powertrain lag tau (the paper uses tau = h)" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.6" min="0.0"/>
    <Boolean name="vehicle.brake_hold" valueReference="6" description="Brakes at standstill: 0 = linear (the paper&apos;s model, brakes through zero into reverse), 1 = hold (w &gt;= 0)" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="battery.anode.radius" valueReference="7" description="Anode particle radius R_p,n" causality="parameter" variability="fixed" initial="exact" unit="m" start="2e-6" min="0.0"/>
    <Float64 name="battery.anode.diffusivity" valueReference="8" description="Anode solid diffusivity D_n" causality="parameter" variability="fixed" initial="exact" unit="m2/s" start="3.9e-14" min="0.0"/>
    <Float64 name="battery.anode.c_max" valueReference="9" description="Anode maximum concentration c_max,n" causality="parameter" variability="fixed" initial="exact" unit="mol/m3" start="30555.0" min="0.0"/>
    <Float64 name="battery.anode.thickness" valueReference="10" description="Anode thickness L_n" causality="parameter" variability="fixed" initial="exact" unit="m" start="8.8e-5" min="0.0"/>
    <Float64 name="battery.anode.active_fraction" valueReference="11" description="Anode active volume fraction eps_s,n" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.49" min="0.0" max="1.0"/>
    <Float64 name="battery.anode.c_init" valueReference="12" description="Anode initial concentration (must be &lt; c_max,n)" causality="parameter" variability="fixed" initial="exact" unit="mol/m3" start="22610.7" min="0.0"/>
    <Float64 name="battery.anode.m_ref" valueReference="13" description="Anode exchange-current constant m_ref,n [(A/m2)(m3/mol)^1.5]" causality="parameter" variability="fixed" initial="exact" unit="A.m2.5/mol1.5" start="4.854e-6" min="0.0"/>
    <Float64 name="battery.cathode.radius" valueReference="14" description="Cathode particle radius R_p,p" causality="parameter" variability="fixed" initial="exact" unit="m" start="2e-6" min="0.0"/>
    <Float64 name="battery.cathode.diffusivity" valueReference="15" description="Cathode solid diffusivity D_p" causality="parameter" variability="fixed" initial="exact" unit="m2/s" start="1e-14" min="0.0"/>
    <Float64 name="battery.cathode.c_max" valueReference="16" description="Cathode maximum concentration c_max,p" causality="parameter" variability="fixed" initial="exact" unit="mol/m3" start="51555.0" min="0.0"/>
    <Float64 name="battery.cathode.thickness" valueReference="17" description="Cathode thickness L_p" causality="parameter" variability="fixed" initial="exact" unit="m" start="8e-5" min="0.0"/>
    <Float64 name="battery.cathode.active_fraction" valueReference="18" description="Cathode active volume fraction eps_s,p" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.59" min="0.0" max="1.0"/>
    <Float64 name="battery.cathode.c_init" valueReference="19" description="Cathode initial concentration (must be &lt; c_max,p)" causality="parameter" variability="fixed" initial="exact" unit="mol/m3" start="25777.5" min="0.0"/>
    <Float64 name="battery.cathode.m_ref" valueReference="20" description="Cathode exchange-current constant m_ref,p [(A/m2)(m3/mol)^1.5]" causality="parameter" variability="fixed" initial="exact" unit="A.m2.5/mol1.5" start="2.252e-6" min="0.0"/>
    <Float64 name="battery.area" valueReference="21" description="Electrode plate area A" causality="parameter" variability="fixed" initial="exact" unit="m2" start="0.060459444" min="0.0"/>
    <Float64 name="battery.c_electrolyte" valueReference="22" description="Electrolyte concentration c_e" causality="parameter" variability="fixed" initial="exact" unit="mol/m3" start="1000.0" min="0.0"/>
    <Float64 name="battery.temperature" valueReference="23" description="Cell temperature T (isothermal)" causality="parameter" variability="fixed" initial="exact" unit="K" displayUnit="degC" start="298.15" min="0.0"/>
    <Float64 name="battery.contact_resistance" valueReference="24" description="Contact (film) resistance R_f" causality="parameter" variability="fixed" initial="exact" unit="Ohm" start="0.0" min="0.0"/>
    <Float64 name="battery.v_min" valueReference="25" description="Lower end of the voltage window" causality="parameter" variability="fixed" initial="exact" unit="V" start="2.8" min="0.0"/>
    <Float64 name="battery.v_max" valueReference="26" description="Upper end of the voltage window (must be &gt; v_min)" causality="parameter" variability="fixed" initial="exact" unit="V" start="4.2" min="0.0"/>
    <Int32 name="battery.shells" valueReference="27" description="Radial resolution M: finite-volume shells per particle" causality="parameter" variability="fixed" initial="exact" start="20" min="3" max="64"/>
    <Enumeration name="bms.mode" valueReference="28" description="Power-loop mode (0=ideal, 1=literal). ideal: The BMS drives the sensed power to the request (K_b -&gt; infinity). literal: Paper Eq. 10 with the literal K_b (u = 0.29 u_cmd: the attack-free follower collides)." causality="parameter" variability="fixed" initial="exact" declaredType="PowerLoop" start="0"/>
    <Float64 name="bms.kappa" valueReference="29" description="u/P converter gain kappa" causality="parameter" variability="fixed" initial="exact" unit="W.s2/m" start="10.0" min="0.0"/>
    <Float64 name="bms.kb" valueReference="30" description="BMS proportional gain K_b (literal power loop)" causality="parameter" variability="fixed" initial="exact" unit="A/W" start="0.1" min="0.0"/>
    <Boolean name="bms.current_limit" valueReference="31" description="BMS current window [-I_ch, I_dis] and [v_min, v_max]: 0 = off (an infeasible request or V outside the window fails the step), 1 = on (the current saturates at the window&apos;s edge)" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="bms.i_discharge_max" valueReference="32" description="BMS discharge current limit I_dis" causality="parameter" variability="fixed" initial="exact" unit="A" start="30.0" min="0.0"/>
    <Float64 name="bms.i_charge_max" valueReference="33" description="BMS charge (regeneration) current limit I_ch: I &gt;= -I_ch" causality="parameter" variability="fixed" initial="exact" unit="A" start="15.0" min="0.0"/>
    <Enumeration name="leader.profile" valueReference="34" description="Leader speed source (0=us06, 1=udds, 2=hwfet, 3=constant, 4=external). us06: EPA US06 Supplemental FTP (600 s), the paper&apos;s profile. udds: EPA Urban Dynamometer Driving Schedule (1369 s). hwfet: EPA Highway Fuel Economy Test (765 s). constant: Constant speed leader.initial_speed. external: w_c and a_c supplied by the caller every step (platoon chaining)." causality="parameter" variability="fixed" initial="exact" declaredType="LeaderProfile" start="0"/>
    <Float64 name="leader.time_offset" valueReference="35" description="Where in the drive cycle the run starts" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.0" min="0.0"/>
    <Float64 name="leader.initial_speed" valueReference="36" description="Speed added to the cycle (the constant leader&apos;s speed)" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    <Float64 name="residual.lambda" valueReference="37" description="Motion-estimator pole lambda (0 selects 1/tau)" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="0.0" min="0.0"/>
    <Float64 name="residual.observer_gain" valueReference="38" description="Battery-observer voltage-injection gain" causality="parameter" variability="fixed" initial="exact" unit="1/(V.s)" start="0.05" min="0.0"/>
    <Enumeration name="defender.mode" valueReference="39" description="Defender (0=off, 1=baseline, 2=oracle, 3=ppo, 4=external, 5=ppo_paper). off: u_RL = 0 (no defender). baseline: Model-based baseline: cancels the net disturbance estimated from the motion residual. oracle: Oracle bound: knows the attack exactly (what no defender can beat). ppo: The recommended embedded PPO policy (incremental, odd in the residuals, on the baseline). external: u_RL from the u_rl input (an external agent), sampled at the agent sample times. ppo_paper: The paper-faithful embedded PPO policy (memoryless on [e, r_v])." causality="parameter" variability="tunable" initial="exact" declaredType="DefenderMode" start="0"/>
    <Float64 name="defender.sample_time" valueReference="40" description="Agent sample time T_s" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.1" min="1e-6"/>
    <Float64 name="defender.a_min" valueReference="41" description="Lower action bound a_min of u_RL" causality="parameter" variability="tunable" initial="exact" unit="m/s2" start="-10.0" max="0.0"/>
    <Float64 name="defender.a_max" valueReference="42" description="Upper action bound a_max of u_RL" causality="parameter" variability="tunable" initial="exact" unit="m/s2" start="10.0" min="0.0"/>
    <Int32 name="noise.seed" valueReference="43" description="Seed of the measurement-noise generator (xoshiro256**)" causality="parameter" variability="fixed" initial="exact" start="1" min="0" max="2147483647"/>
    <Float64 name="noise.gap.sigma" valueReference="44" description="Measurement noise: standard deviation on the gap d" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0" min="0.0"/>
    <Float64 name="noise.gap.bias" valueReference="45" description="Measurement noise: constant bias on the gap d" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0"/>
    <Float64 name="noise.speed.sigma" valueReference="46" description="Measurement noise: standard deviation on the ego speed w" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    <Float64 name="noise.speed.bias" valueReference="47" description="Measurement noise: constant bias on the ego speed w" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="km/h" start="0.0"/>
    <Float64 name="noise.accel.sigma" valueReference="48" description="Measurement noise: standard deviation on the ego acceleration a" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="0.0" min="0.0"/>
    <Float64 name="noise.accel.bias" valueReference="49" description="Measurement noise: constant bias on the ego acceleration a" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="0.0"/>
    <Float64 name="noise.pred_speed.sigma" valueReference="50" description="Measurement noise: standard deviation on the received predecessor speed w_c" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="km/h" start="0.0" min="0.0"/>
    <Float64 name="noise.pred_speed.bias" valueReference="51" description="Measurement noise: constant bias on the received predecessor speed w_c" causality="parameter" variability="fixed" initial="exact" unit="m/s" displayUnit="km/h" start="0.0"/>
    <Float64 name="noise.pred_accel.sigma" valueReference="52" description="Measurement noise: standard deviation on the received predecessor acceleration a_c" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="0.0" min="0.0"/>
    <Float64 name="noise.pred_accel.bias" valueReference="53" description="Measurement noise: constant bias on the received predecessor acceleration a_c" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="0.0"/>
    <Float64 name="noise.voltage.sigma" valueReference="54" description="Measurement noise: standard deviation on the terminal voltage V" causality="parameter" variability="fixed" initial="exact" unit="V" start="0.0" min="0.0"/>
    <Float64 name="noise.voltage.bias" valueReference="55" description="Measurement noise: constant bias on the terminal voltage V" causality="parameter" variability="fixed" initial="exact" unit="V" start="0.0"/>
    <Float64 name="noise.current.sigma" valueReference="56" description="Measurement noise: standard deviation on the current sensor (observer input)" causality="parameter" variability="fixed" initial="exact" unit="A" start="0.0" min="0.0"/>
    <Float64 name="noise.current.bias" valueReference="57" description="Measurement noise: constant bias on the current sensor (observer input)" causality="parameter" variability="fixed" initial="exact" unit="A" start="0.0"/>
    <Float64 name="solver.internal_step" valueReference="58" description="Internal RK4 step (independent of the communication step)" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.01" min="1e-6" max="1.0"/>
    <Enumeration name="solver.voltage_window" valueReference="59" description="When V leaves [v_min, v_max] (0=error, 1=warn). error: Stop the run with a voltage-window error. warn: Keep going (the model counts the internal steps where V left the window)." causality="parameter" variability="fixed" initial="exact" declaredType="WindowPolicy" start="0"/>
    <Float64 name="link.packet_period" valueReference="60" description="Period of the V2V packet slots (where jamming can lose a packet)" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.1" min="0.001" max="60.0"/>
    <Enumeration name="link.fallback" valueReference="61" description="What the controller does while packets are lost (0=hold, 1=acc). hold: Hold the last data received (speed and acceleration) until packets arrive again. acc: ACC from the ego&apos;s own sensors while packets are lost: radar gap and closing speed, no a_c feed-forward." causality="parameter" variability="fixed" initial="exact" declaredType="Fallback" start="0"/>
    <Int32 name="link.seed" valueReference="62" description="Seed of the packet-loss generator (xoshiro256**)" causality="parameter" variability="fixed" initial="exact" start="1" min="0" max="2147483647"/>
    <Float64 name="link.max_delay" valueReference="63" description="Largest allowed link delay attack.delay (for the external leader its inputs are kept for the last 256 communication steps)" causality="parameter" variability="fixed" initial="exact" unit="s" start="2.0" min="0.0"/>
    <Boolean name="link.coordinated" valueReference="64" description="Speed attack on the link: 0 = independent (w_c + Delta_w), 1 = coordinated (w_c + Delta_w + the integral of Delta_a: a consistent speed/acceleration pair)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="defender.threshold" valueReference="65" description="Detector threshold theta on |r_v|: at an agent sample with |r_v| &lt;= theta the baseline and the incremental policy hold u_RL (u_k = u_k-1) and the memoryless policy gives 0; the oracle and the external agent always act. 0 = off (act at every sample). Pick it from the false-alarm table of the noise level" causality="parameter" variability="tunable" initial="exact" unit="m/s2" start="0.0" min="0.0"/>
    <Float64 name="nominal.tau" valueReference="66" description="Defender&apos;s model: powertrain lag tau the motion estimator and the baseline assume (default = the plant&apos;s default; set vehicle.tau alone for a mismatched plant)" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.6" min="0.0"/>
    <Float64 name="nominal.kappa" valueReference="67" description="Defender&apos;s model: u/P gain kappa the oracle converts the current attack with (default = the plant&apos;s default bms.kappa)" causality="parameter" variability="fixed" initial="exact" unit="W.s2/m" start="10.0" min="0.0"/>
    <Float64 name="nominal.anode_active_fraction" valueReference="68" description="Defender&apos;s model: anode active volume fraction of the battery observer&apos;s cell (capacity; default = the plant&apos;s default; lower the plant&apos;s for an aged cell)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.49" min="0.0" max="1.0"/>
    <Float64 name="nominal.cathode_active_fraction" valueReference="69" description="Defender&apos;s model: cathode active volume fraction of the battery observer&apos;s cell (default = the plant&apos;s default)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.59" min="0.0" max="1.0"/>
    <Float64 name="nominal.contact_resistance" valueReference="70" description="Defender&apos;s model: film resistance of the battery observer&apos;s cell (default = the plant&apos;s default; raise the plant&apos;s for an aged cell)" causality="parameter" variability="fixed" initial="exact" unit="Ohm" start="0.0" min="0.0"/>
    <Float64 name="nominal.temperature" valueReference="71" description="Defender&apos;s model: temperature of the battery observer&apos;s cell (default = the plant&apos;s default)" causality="parameter" variability="fixed" initial="exact" unit="K" displayUnit="degC" start="298.15" min="0.0"/>
    <Float64 name="attack.delta_a" valueReference="100" description="Acceleration attack Delta_a, added to the communicated a_c" causality="input" variability="continuous" unit="m/s2" start="0.0"/>
    <Float64 name="attack.delta_i" valueReference="101" description="Current-sensor attack Delta_I, added to the sensed battery current" causality="input" variability="continuous" unit="A" start="0.0"/>
    <Float64 name="leader.w_c" valueReference="102" description="Predecessor speed w_c (used when leader.profile = 4, external)" causality="input" variability="continuous" unit="m/s" displayUnit="km/h" start="0.0"/>
    <Float64 name="leader.a_c" valueReference="103" description="Predecessor acceleration a_c (used when leader.profile = 4, external)" causality="input" variability="continuous" unit="m/s2" start="0.0"/>
    <Float64 name="defender.u_rl" valueReference="104" description="Defender action u_RL from an external agent (used when defender.mode = 4, sampled every T_s)" causality="input" variability="continuous" unit="m/s2" start="0.0"/>
    <Float64 name="attack.delta_w" valueReference="105" description="Speed attack Delta_w, added to the communicated w_c (with link.coordinated = 1 the attacker also adds its integrated Delta_a)" causality="input" variability="continuous" unit="m/s" displayUnit="km/h" start="0.0"/>
    <Float64 name="attack.delta_v" valueReference="106" description="Voltage-sensor attack Delta_V, added to the sensed terminal voltage (the BMS power loop and the battery observer read it)" causality="input" variability="continuous" unit="V" start="0.0" min="-1.0" max="1.0"/>
    <Float64 name="attack.delta_kp" valueReference="107" description="Tampering of the controller&apos;s proportional gain: it uses k_p*(1 + value); 0 = untampered (the motion estimator keeps the nominal k_p)" causality="input" variability="continuous" unit="1" start="0.0" min="-1.0" max="10.0"/>
    <Float64 name="attack.delta_kd" valueReference="108" description="Tampering of the controller&apos;s derivative gain: it uses k_d*(1 + value); 0 = untampered (the motion estimator keeps the nominal k_d)" causality="input" variability="continuous" unit="1" start="0.0" min="-1.0" max="10.0"/>
    <Float64 name="attack.delta_h" valueReference="109" description="Tampering of the controller&apos;s time headway: it uses h*(1 + value); 0 = untampered (the motion estimator keeps the nominal h)" causality="input" variability="continuous" unit="1" start="0.0" min="-1.0" max="10.0"/>
    <Float64 name="attack.loss" valueReference="110" description="Jamming of the link: probability that a packet (every link.packet_period) is lost; 1 = every packet, 0 = the ideal link" causality="input" variability="continuous" unit="1" start="0.0" min="0.0" max="1.0"/>
    <Float64 name="attack.delay" valueReference="111" description="Delay of the link: the controller receives the predecessor&apos;s data of t - delay (at most link.max_delay; a replay of a recorded window is a delay)" causality="input" variability="continuous" unit="s" start="0.0" min="0.0"/>
    <Float64 name="d" valueReference="1000" description="Gap to the predecessor d" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="w" valueReference="1001" description="Ego speed w" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="a" valueReference="1002" description="Ego acceleration a (the powertrain/brake actuator&apos;s, first-order lag of u)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="a_real" valueReference="1003" description="Realised acceleration dw/dt (0 while the brakes hold the car at standstill)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="e" valueReference="1004" description="Spacing error e = d - h*w - d_r" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="e_dot" valueReference="1005" description="Spacing-error rate de/dt = w_c - w - h*a" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="w_c" valueReference="1006" description="Predecessor speed w_c" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="a_c" valueReference="1007" description="Predecessor acceleration a_c (true, before the attack)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="delta_a" valueReference="1008" description="Acceleration attack Delta_a on the communicated a_c" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="delta_i" valueReference="1009" description="Current-sensor attack Delta_I" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="u_req" valueReference="1010" description="CACC request u_req&apos; = kp*e + kd*de/dt + a_c + Delta_a" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="u_rl" valueReference="1011" description="Defender action u_RL (zero-order hold)" causality="output" variability="discrete" initial="calculated" unit="m/s2"/>
    <Float64 name="u_cmd" valueReference="1012" description="Command to the u/P converter u_cmd = u_req&apos; + u_RL" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="p_req" valueReference="1013" description="Power request P_req = kappa*u_cmd" causality="output" variability="continuous" initial="calculated" unit="W"/>
    <Float64 name="current" valueReference="1014" description="Battery current I (&gt; 0 discharge)" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="current_sensed" valueReference="1015" description="Sensed current I + Delta_I" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="voltage" valueReference="1016" description="Terminal voltage V" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="ocv" valueReference="1017" description="Open-circuit voltage at the surface stoichiometries" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="power" valueReference="1018" description="Delivered power P = V*I" causality="output" variability="continuous" initial="calculated" unit="W"/>
    <Float64 name="u" valueReference="1019" description="Powertrain input u = P/kappa" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="bms_limit" valueReference="1020" description="BMS current window active: 0 none, +1 discharge side (I_dis or V = v_min), -1 charge side (-I_ch or V = v_max)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="cs_anode" valueReference="1021" description="Anode surface concentration c_a (the paper&apos;s anode concentration)" causality="output" variability="continuous" initial="calculated" unit="mol/m3"/>
    <Float64 name="cs_cathode" valueReference="1022" description="Cathode surface concentration" causality="output" variability="continuous" initial="calculated" unit="mol/m3"/>
    <Float64 name="soc" valueReference="1023" description="State of charge (anode mean stoichiometry on its 0-100 % window)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="r_v_d" valueReference="1024" description="Motion residual, gap component d_m - d_hat (measured gap)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="r_v_w" valueReference="1025" description="Motion residual, speed component w_m - w_hat (measured speed)" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="r_v" valueReference="1026" description="Motion residual r_v = a_m - a_hat (measured acceleration; the agent&apos;s observation)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="r_b" valueReference="1027" description="Battery residual r_b = V_m - V_hat (measured voltage, with the attack Delta_V)" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="v_hat" valueReference="1028" description="Battery observer&apos;s voltage V_hat" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="charge" valueReference="1029" description="Charge delivered since the start, integral of I dt" causality="output" variability="continuous" initial="calculated" unit="C" displayUnit="A.h"/>
    <Float64 name="unsafe_gap" valueReference="1030" description="1 while d &lt; d_r" causality="output" variability="discrete" initial="calculated" unit="1"/>
    <Float64 name="collision" valueReference="1031" description="1 once d &lt;= 0 has occurred" causality="output" variability="discrete" initial="calculated" unit="1"/>
    <Float64 name="min_margin" valueReference="1032" description="Running min(d - d_r)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="delta_w" valueReference="1033" description="Speed attack Delta_w on the communicated w_c" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="delta_v" valueReference="1034" description="Voltage-sensor attack Delta_V" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="w_c_rx" valueReference="1035" description="Predecessor speed as received (delayed or held by the link, with Delta_w and the coordinated attacker&apos;s integrated Delta_a)" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="a_c_rx" valueReference="1036" description="Predecessor acceleration as received (delayed or held by the link, with Delta_a)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="link_lost" valueReference="1037" description="1 while the receiver misses the packets of the link" causality="output" variability="discrete" initial="calculated" unit="1"/>
    <Float64 name="r_link_w" valueReference="1038" description="Link residual, speed: received w_c - locally predicted w_c" causality="output" variability="continuous" initial="calculated" unit="m/s" displayUnit="km/h"/>
    <Float64 name="r_link_a" valueReference="1039" description="Link residual, acceleration: received a_c - locally predicted a_c" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="r_u" valueReference="1040" description="Controller residual: the issued request u_req&apos; - the nominal CACC law (untampered k_p, k_d, h) on the measured signals and the received data" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1000" dependencies=""/>
    <Output valueReference="1001" dependencies=""/>
    <Output valueReference="1002" dependencies=""/>
    <Output valueReference="1003" dependencies=""/>
    <Output valueReference="1004" dependencies=""/>
    <Output valueReference="1005" dependencies="102"/>
    <Output valueReference="1006" dependencies="102"/>
    <Output valueReference="1007" dependencies="103"/>
    <Output valueReference="1008" dependencies="100"/>
    <Output valueReference="1009" dependencies="101"/>
    <Output valueReference="1010" dependencies="100 102 103 105 107 108 109 111"/>
    <Output valueReference="1011" dependencies=""/>
    <Output valueReference="1012" dependencies="100 102 103 105 107 108 109 111"/>
    <Output valueReference="1013" dependencies="100 102 103 105 107 108 109 111"/>
    <Output valueReference="1014" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1015" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1016" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1017" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1018" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1019" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1020" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1021" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1022" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1023" dependencies=""/>
    <Output valueReference="1024" dependencies=""/>
    <Output valueReference="1025" dependencies=""/>
    <Output valueReference="1026" dependencies=""/>
    <Output valueReference="1027" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1028" dependencies="100 101 102 103 105 106 107 108 109 111"/>
    <Output valueReference="1029" dependencies=""/>
    <Output valueReference="1030" dependencies=""/>
    <Output valueReference="1031" dependencies=""/>
    <Output valueReference="1032" dependencies=""/>
    <Output valueReference="1033" dependencies="105"/>
    <Output valueReference="1034" dependencies="106"/>
    <Output valueReference="1035" dependencies="102 105 111"/>
    <Output valueReference="1036" dependencies="100 103 111"/>
    <Output valueReference="1037" dependencies=""/>
    <Output valueReference="1038" dependencies="105 111"/>
    <Output valueReference="1039" dependencies="100 111"/>
    <Output valueReference="1040" dependencies="107 108 109"/>
    <InitialUnknown valueReference="1000" dependencies="1 4 34 35 36 102"/>
    <InitialUnknown valueReference="1001" dependencies="34 35 36 102"/>
    <InitialUnknown valueReference="1002" dependencies=""/>
    <InitialUnknown valueReference="1003" dependencies=""/>
    <InitialUnknown valueReference="1004" dependencies=""/>
    <InitialUnknown valueReference="1005" dependencies=""/>
    <InitialUnknown valueReference="1006" dependencies="34 35 36 102"/>
    <InitialUnknown valueReference="1007" dependencies="34 35 103"/>
    <InitialUnknown valueReference="1008" dependencies="100"/>
    <InitialUnknown valueReference="1009" dependencies="101"/>
    <InitialUnknown valueReference="1010" dependencies="34 35 100 103 105 109 111"/>
    <InitialUnknown valueReference="1011" dependencies=""/>
    <InitialUnknown valueReference="1012" dependencies="34 35 100 103 105 109 111"/>
    <InitialUnknown valueReference="1013" dependencies="29 34 35 100 103 105 109 111"/>
    <InitialUnknown valueReference="1014" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1015" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1016" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1017" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1018" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1019" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1020" dependencies=""/>
    <InitialUnknown valueReference="1021" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1022" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1023" dependencies="9 10 11 12 16 17 18 19 25 26"/>
    <InitialUnknown valueReference="1024" dependencies="45"/>
    <InitialUnknown valueReference="1025" dependencies="47"/>
    <InitialUnknown valueReference="1026" dependencies="49"/>
    <InitialUnknown valueReference="1027" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 55 57 68 69 70 71 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1028" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 27 28 29 30 34 35 57 68 69 70 71 100 101 103 105 106 109 111"/>
    <InitialUnknown valueReference="1029" dependencies=""/>
    <InitialUnknown valueReference="1030" dependencies="34 102"/>
    <InitialUnknown valueReference="1031" dependencies=""/>
    <InitialUnknown valueReference="1032" dependencies="1 34 35 36 102"/>
    <InitialUnknown valueReference="1033" dependencies="105"/>
    <InitialUnknown valueReference="1034" dependencies="106"/>
    <InitialUnknown valueReference="1035" dependencies="34 35 36 102 105"/>
    <InitialUnknown valueReference="1036" dependencies="34 35 100 103 111"/>
    <InitialUnknown valueReference="1037" dependencies=""/>
    <InitialUnknown valueReference="1038" dependencies="51 105"/>
    <InitialUnknown valueReference="1039" dependencies="53 100 111"/>
    <InitialUnknown valueReference="1040" dependencies="45 47 49 109"/>
  </ModelStructure>
</fmiModelDescription>
